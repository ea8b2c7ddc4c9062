"""Real processes: the ``rotcli`` console script, ``python -m rotcli``, and start-up cost."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation as SciRot

ROOT = Path(__file__).resolve().parents[2]
Q = SciRot.from_euler("XYZ", [10, 20, 30], degrees=True).as_quat(scalar_first=True)


def _env():
    env = dict(os.environ)
    env["PYTHONPATH"] = str(ROOT) + os.pathsep + env.get("PYTHONPATH", "")
    env.pop("ROTCLI_DEBUG", None)
    return env


def _run(argv, **kwargs):
    return subprocess.run(argv, capture_output=True, text=True, timeout=60, env=_env(),
                          cwd=ROOT, **kwargs)


def test_console_script():
    exe = shutil.which("rotcli")
    if exe is None:
        pytest.skip("the rotcli console script is not installed")
    proc = _run([exe, "convert", "--opk", "10", "20", "30", "--to", "quat"])
    assert proc.returncode == 0 and proc.stderr == ""
    np.testing.assert_allclose([float(v) for v in proc.stdout.split()], Q, rtol=0, atol=1e-12)
    bad = _run([exe, "convert", "--quat", "0", "0", "0", "0"])
    assert bad.returncode == 1 and bad.stdout == ""
    assert bad.stderr.startswith("rotcli: error: ") and "Traceback" not in bad.stderr
    usage = _run([exe, "matrix", "--opk", "1", "2"])
    assert usage.returncode == 2 and "Traceback" not in usage.stderr


def test_python_dash_m():
    proc = _run([sys.executable, "-m", "rotcli", "matrix", "--opk", "10", "20", "30"])
    assert proc.returncode == 0 and proc.stderr == ""
    got = np.array([[float(v) for v in line.split()] for line in proc.stdout.splitlines()])
    np.testing.assert_allclose(got, SciRot.from_euler("XYZ", [10, 20, 30], degrees=True).as_matrix(),
                               rtol=0, atol=1e-12)
    warn = _run([sys.executable, "-m", "rotcli", "convert", "--opk", "0", "90", "0", "--to", "opk"])
    assert warn.returncode == 0
    assert warn.stderr.startswith("rotcli: warning: gimbal lock") and "warning" not in warn.stdout


def test_convert_does_not_import_pyproj_or_rich():
    code = (
        "import sys\n"
        "from rotcli.cli.main import main\n"
        "rc = main(['convert', '--opk', '1', '2', '3', '--to', 'quat'])\n"
        "print('pyproj' in sys.modules, 'rich' in sys.modules, rc)\n"
    )
    proc = _run([sys.executable, "-c", code])
    assert proc.returncode == 0, proc.stderr
    lines = proc.stdout.splitlines()
    assert len(lines) == 2
    assert lines[1] == "False False 0"
    # And measured the other way: -X importtime lists every module imported.
    proc = _run([sys.executable, "-X", "importtime", "-m", "rotcli", "convert", "--opk", "1", "2",
                 "3", "--to", "quat"])
    assert proc.returncode == 0
    imported = {line.rsplit("|", 1)[-1].strip() for line in proc.stderr.splitlines()
                if line.startswith("import time:")}
    # (importlib.import_module is not logged, only what it imports in turn.)
    assert "rotcli.cli.options" in imported
    assert not [name for name in imported if name.split(".")[0] in ("pyproj", "rich")]


def test_transform_of_a_csv_loads_no_las_pyproj_or_rich(tmp_path):
    # The point-file path of a CSV: the LAS module (and laspy), pyproj and rich stay unloaded;
    # a file of one chunk starts no threads (concurrent.futures not loaded).
    src, dst = tmp_path / "p.csv", tmp_path / "out.csv"
    src.write_text("x,y,z\n1,2,3\n4,5,6\n")
    code = (
        "import sys\n"
        "from rotcli.cli.main import main\n"
        f"rc = main(['transform', {str(src)!r}, '--opk', '10', '20', '30', '--translation', "
        f"'100', '200', '0', '-o', {str(dst)!r}])\n"
        "print(rc, *sorted(name for name in sys.modules if name == 'rotcli.io.las' or "
        "name.split('.')[0] in ('laspy', 'lazrs', 'pyproj', 'rich', 'concurrent')))\n"
    )
    proc = _run([sys.executable, "-c", code])
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.split() == ["0"]
    header, *rows = dst.read_text().splitlines()
    want = SciRot.from_euler("XYZ", [10, 20, 30], degrees=True).apply([[1, 2, 3], [4, 5, 6]])
    assert header == "x,y,z"
    np.testing.assert_allclose([[float(v) for v in row.split(",")] for row in rows],
                               want + [100, 200, 0], rtol=0, atol=1e-9)


def test_transform_of_several_chunks_runs_threads_without_concurrent_futures(tmp_path):
    # 2-3 MiB: three 1 MiB chunks on two worker threads (rotcli.io.threads), below the
    # four at which the numpy engine forks processes instead
    src, dst = tmp_path / "p.csv", tmp_path / "out.csv"
    pts = np.arange(3 * 45_000, dtype=float).reshape(-1, 3) / 7
    src.write_text("x,y,z\n" + "".join(f"{a!r},{b!r},{c!r}\n" for a, b, c in pts.tolist()))
    assert 2 << 20 < src.stat().st_size < 3 << 20
    code = (
        "import sys\n"
        "from rotcli.cli.main import main\n"
        f"rc = main(['transform', {str(src)!r}, '--opk', '10', '20', '30', '-o', {str(dst)!r}])\n"
        "import threading\n"
        "print(rc, 'concurrent' in sys.modules, threading.active_count())\n"
    )
    proc = _run([sys.executable, "-c", code])
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.split() == ["0", "False", "1"]   # and every worker thread joined
    rows = dst.read_text().splitlines()[1:]
    want = SciRot.from_euler("XYZ", [10, 20, 30], degrees=True).apply(pts)
    np.testing.assert_allclose([[float(v) for v in row.split(",")] for row in rows], want,
                               rtol=0, atol=1e-9)


def test_the_command_collects_young_garbage_less_often_a_program_does_not():
    """As the command (here ``python -m rotcli``'s way: argv[0] is "-m" while the package
    imports), rotcli raises the first GC threshold; imported by a program it leaves the
    interpreter's settings alone."""
    code = ("import gc, sys\n"
            "sys.argv[0] = sys.argv[1]\n"
            "import rotcli\n"
            "from rotcli.startup import GC_YOUNG_THRESHOLD\n"
            "print(gc.get_threshold()[0] == GC_YOUNG_THRESHOLD, gc.get_threshold()[1:])\n")
    as_command = _run([sys.executable, "-c", code, "-m"])
    as_library = _run([sys.executable, "-c", code, "myscript.py"])
    defaults = _run([sys.executable, "-c", "import gc; print(gc.get_threshold()[1:])"])
    assert as_command.returncode == as_library.returncode == 0, (as_command.stderr, as_library.stderr)
    assert as_command.stdout.split(" ", 1) == ["True", defaults.stdout]
    assert as_library.stdout.split(" ", 1) == ["False", defaults.stdout]
