"""The README's test command (`python -m pytest`) runs the package's docstring examples."""

from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def test_python_m_pytest_collects_the_package_doctests(request):
    # The configuration in effect (pyproject.toml's [tool.pytest.ini_options]): a bare
    # `python -m pytest` from the root collects rotcli/ and runs its modules' doctests.
    config = request.config
    assert "rotcli" in config.getini("testpaths")
    assert config.getoption("doctestmodules") is True
    ignored = [Path(p).resolve() for p in (config.getoption("ignore") or [])]
    assert (ROOT / "rotcli").resolve() not in ignored
    assert (ROOT / "rotcli" / "io" / "engine.py").is_file()
