"""`.ci/run` must run exactly the README's test command (the Quickstart's second line)."""

from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def test_ci_runs_the_readme_test_command():
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    block = readme.split("## Quickstart", 1)[1].split("```sh", 1)[1].split("```", 1)[0]
    lines = [line for line in block.strip().splitlines() if line.strip()]
    assert len(lines) == 2, "the Quickstart is exactly two commands"
    ci = (ROOT / ".ci" / "run").read_text(encoding="utf-8").splitlines()
    assert lines[1] in ci


def test_ci_runs_the_suite_on_both_engines_as_the_readme_says():
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    ci = (ROOT / ".ci" / "run").read_text(encoding="utf-8").splitlines()
    numpy_run = "ROTCLI_ENGINE=numpy python -m pytest"
    assert numpy_run in ci
    assert f"`{numpy_run}`" in readme.split("## Point-file engine", 1)[1].split("\n## ", 1)[0]
