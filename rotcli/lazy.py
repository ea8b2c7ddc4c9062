"""Package attributes imported on first use (PEP 562), for ``rotcli``, ``rotcli.math``
and ``rotcli.io``: a command loads only the modules it runs, and ``import rotcli``
alone loads no numpy.  Standard library only."""

from __future__ import annotations

import importlib
import sys

__all__ = ["lazy_attributes"]


def lazy_attributes(package: str, table: dict[str, str]):
    """``(__getattr__, __dir__)`` for ``package``, whose names in ``table`` (name ->
    module) are imported from that module on first access, then kept as plain attributes.

    Examples
    --------
    >>> getattr_, dir_ = lazy_attributes("rotcli", {"dedent": "textwrap"})
    >>> getattr_("dedent")("  a")
    'a'
    >>> "dedent" in dir_()
    True
    """

    def __getattr__(name: str):
        module = table.get(name)
        if module is None:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        value = getattr(importlib.import_module(module), name)
        setattr(sys.modules[package], name, value)   # the next access is a plain attribute
        return value

    def __dir__():
        return sorted({*vars(sys.modules[package]), *table})

    return __getattr__, __dir__
