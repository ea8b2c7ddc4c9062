"""A value on the command line and the same value in a file row: same result or same error.

Issue 11 item 4 (SPEC §4): every bad-value case runs both ways, through main()
as a user runs it, and the message after the location (``--quat:`` or
``FILE:LINE:``) must be the same; accepted values must give the same numbers
and the same warnings.
"""

import re

import numpy as np
import pytest

from rotcli.math import forms

from cliutil import run  # noqa: E402  (tests/cli helpers)

REFLECTION = ["1", "0", "0", "0", "1", "0", "0", "0", "-1"]
CASES = [
    # (form, values, extra options)
    ("opk", ["nan", "0", "0"], []),
    ("opk", ["inf", "0", "0"], []),
    ("opk", ["1e308", "0", "0"], []),                 # finite, but not in radians
    ("opk", ["1e308", "0", "0"], ["--units", "rad"]),  # finite in radians: accepted both ways
    ("opk", ["0", "90", "10"], []),                   # gimbal lock: a warning both ways
    ("quat", ["0", "0", "0", "0"], []),
    ("quat", ["0", "0", "0", "0"], ["--normalize"]),
    ("quat", ["1", "0", "0", "0.1"], []),
    ("quat", ["1", "0", "0", "1.0000003"], []),       # within 1e-6 after renormalising? no: error
    ("quat", ["1.0000005", "0", "0", "0"], []),       # within 1e-6: renormalised, warned
    ("quat", ["2e200", "0", "0", "0"], []),
    ("quat", ["2e200", "0", "0", "0"], ["--normalize"]),
    ("quat", ["1e200", "0", "0", "1e200"], []),
    ("quat", ["nan", "0", "0", "0"], ["--normalize"]),
    ("quat", ["0", "0", "0", "1"], ["--scalar-last"]),
    ("axis-angle", ["0", "0", "0", "30"], []),
    ("axis-angle", ["0", "0", "0", "0"], []),
    ("axis-angle", ["1", "0", "0", "1e308"], []),
    ("axis-angle", ["1e300", "1e300", "0", "10"], []),
    ("axis-angle", ["1", "nan", "0", "10"], []),
    ("matrix", REFLECTION, []),
    ("matrix", ["1", "0", "0", "0", "1", "0", "0", "0", "1.01"], []),
    ("matrix", ["1", "0", "0", "0", "1", "0", "0", "0", "1.01"], ["--orthonormalize"]),
    ("matrix", ["0"] * 9, ["--orthonormalize"]),
    ("matrix", ["nan"] + ["0"] * 8, ["--orthonormalize"]),
    ("rotvec", ["nan", "0", "0"], []),
    ("rotvec", ["1e308", "1e308", "0"], []),
    ("rotvec", ["1e308", "0", "0"], ["--units", "deg"]),
    ("rotvec", ["0", "0", "1e-300"], []),
    ("euler:ZYX", ["1e308", "0", "0"], []),
    ("euler:zxz", ["inf", "0", "0"], []),
    ("euler:ZXZ", ["10", "0", "20"], []),             # proper-Euler lock: a warning both ways
]
# and, for every form of the registry (a new form is covered by adding it), a row of its
# identity with its first number replaced by each of these
REGISTRY = [n for n, f in forms.FORMS.items() if not f.planar] + ["euler:ZXZ", "euler:ros-rpy"]
for _name in REGISTRY:
    _identity = [repr(float(v)) for v in forms.get_form(_name).encode([[[1.0, 0, 0], [0, 1, 0],
                                                                       [0, 0, 1]]])[0][0]]
    for _bad in ("nan", "-inf", "1e308", "-1e300"):
        CASES.append((_name, [_bad, *_identity[1:]], []))
WHERE = re.compile(r"^rotcli: (error|warning): (--[a-z-]+|\S+:[0-9]+): ", re.M)


def single(capsys, form, values, extra):
    if form.startswith("euler:"):
        option = ["--euler", form.split(":")[1]]
    else:
        option = [f"--{form}"]
    return run(capsys, "convert", *option, *values, "--to", "quat", "--format", "csv", *extra)


def in_file(capsys, tmp_path, form, values, extra):
    names = forms.get_form(form).names("--scalar-last" in extra)
    path = tmp_path / "rows.csv"
    path.write_text("id," + ",".join(names) + "\nP1," + ",".join(values) + "\n")
    return run(capsys, "convert", path, "--from", form, "--to", "quat", *extra)


def without_place(err):
    return WHERE.sub(r"rotcli: \1: ", err)


@pytest.mark.parametrize("form, values, extra", CASES,
                         ids=[f"{f}-{'_'.join(v)}-{''.join(e)}" for f, v, e in CASES])
def test_same_result_or_same_error(capsys, tmp_path, form, values, extra):
    code1, out1, err1 = single(capsys, form, values, extra)
    code2, out2, err2 = in_file(capsys, tmp_path, form, values, extra)
    assert code1 == code2, (err1, err2)
    assert "Traceback" not in err1 + err2 and "RuntimeWarning" not in err1 + err2
    assert without_place(err1) == without_place(err2)
    if code1 == 0:
        q1 = [float(v) for v in out1.splitlines()[1].split(",")]
        q2 = [float(v) for v in out2.splitlines()[1].split(",")[1:]]
        assert q1 == q2 and np.all(np.isfinite(q1))
        assert out1.splitlines()[0] == ",".join(out2.splitlines()[0].split(",")[1:])
    else:
        assert code1 == 1 and out1 == "" and out2 == "" and err1.count("\n") == 1
        assert err1.startswith("rotcli: error: --") and str(tmp_path) in err2
