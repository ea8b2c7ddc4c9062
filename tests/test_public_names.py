"""The public names of the lazily loading packages (module ``__getattr__``) all resolve,
to the very objects of the modules that define them."""

import importlib

import pytest

import rotcli
import rotcli.io
import rotcli.math


@pytest.mark.parametrize("package", [rotcli, rotcli.math, rotcli.io], ids=lambda p: p.__name__)
def test_every_name_in_all_resolves(package):
    missing = [name for name in package.__all__ if not hasattr(package, name)]
    assert missing == []
    assert set(package.__all__) <= set(dir(package))
    star: dict = {}
    exec(f"from {package.__name__} import *", star)
    assert set(package.__all__) <= set(star)


def test_lazy_names_are_the_defining_modules_objects():
    for name, module in rotcli.math._EXPORTS.items():
        assert getattr(rotcli.math, name) is getattr(
            importlib.import_module(f"rotcli.math.{module}"), name)
        assert getattr(rotcli, name) is getattr(rotcli.math, name)
    assert rotcli.read_points is importlib.import_module("rotcli.io.table").read_points
    with pytest.raises(AttributeError, match="no attribute 'nope'"):
        rotcli.math.nope
