"""Issue 15 in real processes: closed and failing standard streams, signals, devices.

Each test reproduces a failure of the fault battery (what it did before is in
its docstring).  Every path that could touch a device node goes through a
symlink in tmp_path, so that a regression replaces the link, never /dev/full.
"""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
pytestmark = pytest.mark.skipif(sys.platform == "win32", reason="POSIX shells and signals")


def _env(**extra):
    env = dict(os.environ)
    env["PYTHONPATH"] = str(ROOT) + os.pathsep + env.get("PYTHONPATH", "")
    env.pop("ROTCLI_DEBUG", None)
    env.update(extra)
    return env


def _argv():
    exe = shutil.which("rotcli")
    return [exe] if exe else [sys.executable, "-m", "rotcli"]


def _cmd():
    return " ".join(_argv())


def _sh(script, cwd, **env):
    return subprocess.run(["bash", "-o", "pipefail", "-c", script], capture_output=True,
                          text=True, timeout=60, env=_env(**env), cwd=cwd)


@pytest.fixture(scope="module")
def bad_rows(tmp_path_factory):
    """5000 rows, 4000 of them bad: ~300 KB of skip reports, more than a pipe holds."""
    path = tmp_path_factory.mktemp("bad") / "bad.csv"
    with open(path, "w") as fh:
        fh.write("name,x,y,z\n")
        for i in range(5000):
            fh.write(f"P{i},{i},2,{3 if i % 5 == 0 else 'abc'}\n")
    return path


def test_closed_stderr_does_not_stop_the_job(tmp_path, bad_rows):
    """`… --skip-invalid -o out.csv 2>&1 | head -1` exited 0 without writing out.csv."""
    proc = _sh(f"{_cmd()} transform {bad_rows} --opk 1 2 3 --skip-invalid -o out.csv 2>&1 "
               "| head -1", tmp_path)
    assert proc.returncode == 0
    assert proc.stdout.startswith("rotcli: skipped: ")
    lines = (tmp_path / "out.csv").read_text().splitlines()
    assert len(lines) == 1 + 1000 and lines[-1].startswith("P4995,")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.csv"]


def test_closed_stderr_keeps_data_on_stdout_whole(tmp_path, bad_rows):
    """With the data on stdout (a file) and stderr into `head -1`, the data was cut short."""
    proc = _sh(f"({_cmd()} transform {bad_rows} --opk 1 2 3 --skip-invalid 2>&1 >out.csv "
               "| head -1)", tmp_path)
    assert proc.returncode == 0
    assert len((tmp_path / "out.csv").read_text().splitlines()) == 1001


def test_closed_stderr_keeps_the_exit_status(tmp_path, bad_rows):
    """Bad data with stderr closed is still exit 1, and no partial file."""
    proc = _sh(f"{_cmd()} transform {bad_rows} --opk 1 2 3 -o out.csv 2>&-; echo rc=$?",
               tmp_path)
    assert proc.stdout.strip() == "rc=1"
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("script, message", [
    ("matrix --opk 1 2 3 >&-", "standard output is closed"),
    ("convert --opk 1 2 3 --to quat >&-", "standard output is closed"),
    ("transform --opk 1 2 3 <&-", "standard input is closed"),
])
def test_closed_standard_streams_are_errors(tmp_path, script, message):
    """`>&-` made matrix/convert exit 0 with nothing written; `<&-` was a traceback."""
    proc = _sh(f"{_cmd()} {script}", tmp_path)
    assert proc.returncode == 1
    assert proc.stderr.startswith("rotcli: error: ") and message in proc.stderr
    assert "Traceback" not in proc.stderr and proc.stderr.count("\n") == 1


def test_latin1_terminal_help(tmp_path):
    """`PYTHONIOENCODING=latin-1 rotcli transform --help` was a UnicodeEncodeError."""
    proc = subprocess.run(_argv() + ["transform", "--help"], capture_output=True, timeout=60,
                          env=_env(PYTHONIOENCODING="latin-1"))
    assert proc.returncode == 0 and proc.stderr == b""
    assert b"Usage: rotcli transform" in proc.stdout and b"\\u1d40" in proc.stdout   # Rᵀ


def test_full_disk_names_the_target(tmp_path):
    """ENOSPC said only "No space left on device"; on stdout, matrix tracebacked at exit."""
    (tmp_path / "full").symlink_to("/dev/full")
    (tmp_path / "p.csv").write_text("x,y,z\n1,2,3\n")
    proc = _sh(f"{_cmd()} transform p.csv --opk 1 2 3 -o full", tmp_path)
    assert proc.returncode == 1
    assert proc.stderr == "rotcli: error: full: cannot write: No space left on device\n"
    assert (tmp_path / "full").is_symlink() and Path("/dev/full").is_char_device()
    proc = _sh(f"{_cmd()} matrix --opk 1 2 3 > full", tmp_path)
    assert proc.returncode == 1
    assert proc.stderr == "rotcli: error: <stdout>: No space left on device\n"


def test_fit_writes_both_files_or_neither(tmp_path):
    """A full disk under --residuals left the new -o file and exited 1."""
    rng = np.random.default_rng(5)
    x = rng.normal(size=(10, 3))
    np.savetxt(tmp_path / "s.csv", x, delimiter=",", header="x,y,z", comments="")
    np.savetxt(tmp_path / "t.csv", x + 1, delimiter=",", header="x,y,z", comments="")
    (tmp_path / "r.csv").symlink_to("/dev/full")
    proc = _sh(f"{_cmd()} fit s.csv t.csv -o p.json --residuals r.csv", tmp_path)
    assert proc.returncode == 1 and "r.csv: cannot write: No space left" in proc.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["r.csv", "s.csv", "t.csv"]


def test_output_onto_standard_input_is_refused(tmp_path):
    """`rotcli transform --opk … -o f < f` truncated f to nothing."""
    f = tmp_path / "p.csv"
    f.write_text("x,y,z\n1,2,3\n")
    proc = _sh(f"{_cmd()} transform --opk 1 2 3 -o p.csv < p.csv", tmp_path)
    assert proc.returncode == 1 and "refusing to write over the input" in proc.stderr
    assert f.read_text() == "x,y,z\n1,2,3\n"


@pytest.fixture(scope="module")
def big(tmp_path_factory) -> Path:
    """~8 MiB: big enough for the forked workers, and to be inside the write when signalled."""
    path = tmp_path_factory.mktemp("big") / "big.csv"
    n = 600_000
    i = np.arange(n)
    with open(path, "w") as fh:
        fh.write("x,y,z\n")
        np.savetxt(fh, np.c_[i * 0.5, i * 0.25, -i * 0.125], fmt="%.3f", delimiter=",")
    return path


@pytest.mark.parametrize("signum", [signal.SIGTERM, signal.SIGHUP])
def test_sigterm_and_sighup_remove_the_temporary_file(tmp_path, big, signum):
    """SIGTERM/SIGHUP left .out.csv.XXXX.tmp behind (only SIGINT cleaned up)."""
    work = tmp_path / "w"
    work.mkdir()
    src = big
    out = work / "out.csv"
    out.write_text("old\n")
    proc = subprocess.Popen(_argv() + ["transform", str(src), "--opk", "1", "2", "3",
                                       "-o", str(out)], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, env=_env())
    deadline = time.monotonic() + 30
    while time.monotonic() < deadline and proc.poll() is None:
        if any(p.name.endswith(".tmp") for p in work.iterdir()):
            break
        time.sleep(0.005)
    assert proc.poll() is None, f"finished before the signal: {proc.stderr.read()!r}"
    proc.send_signal(signum)
    _, stderr = proc.communicate(timeout=30)
    assert proc.returncode == 128 + signum and b"Traceback" not in stderr, stderr
    assert [p.name for p in work.iterdir()] == ["out.csv"] and out.read_text() == "old\n"


_INTERRUPT_AT_IMPORT = """
import os, signal, sys
AT = sys.argv[1]
class Hook:
    def find_spec(self, name, path=None, target=None):
        if name == AT:
            os.kill(os.getpid(), signal.SIGINT)   # Ctrl-C just as this module is imported
        return None
sys.meta_path.insert(0, Hook())
sys.argv = [os.path.join(os.path.dirname(sys.executable), "rotcli"), "transform", "--opk", "1", "2", "3"]
from rotcli.cli.main import run
run()
"""


@pytest.mark.parametrize("module", ["rotcli.errors", "numpy", "rotcli.math", "click",
                                    "rotcli.cli.main", "rotcli.cli.commands.transform",
                                    "rotcli.io"])
def test_ctrl_c_from_the_first_line(tmp_path, module):
    """Ctrl-C while rotcli imported its modules was a KeyboardInterrupt traceback."""
    proc = subprocess.run([sys.executable, "-c", _INTERRUPT_AT_IMPORT, module], input=b"",
                          capture_output=True, timeout=60, env=_env())
    assert proc.returncode == 130, proc.stderr
    assert proc.stderr == b"rotcli: interrupted\n"


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="/proc")
def test_workers_die_with_rotcli(big):
    """After `kill -9` of rotcli its forked workers stayed (and held the output pipe open)."""
    src = big
    # forked workers belong to the numpy engine (the compiled one runs chunks on threads)
    proc = subprocess.Popen(_argv() + ["transform", str(src), "--opk", "1", "2", "3"],
                            stdout=subprocess.PIPE, stderr=subprocess.DEVNULL,
                            env=_env(ROTCLI_ENGINE="numpy"))
    proc.stdout.read(1 << 16)   # the workers are running by the first output
    children = [(pid, _started(pid)) for pid in _children(proc.pid)]   # (pid, start time)
    assert children, f"no worker processes were started (rc {proc.poll()})"
    proc.kill()
    proc.wait(timeout=10)
    deadline = time.monotonic() + 10
    while time.monotonic() < deadline and any(_alive(c) for c in children):
        time.sleep(0.02)
    left = [c for c in children if _alive(c)]
    for pid, _ in left:   # do not leak them into the rest of the run
        os.kill(pid, signal.SIGKILL)
    assert not left
    # and the reader gets EOF (no worker holds the pipe)
    while proc.stdout.read(1 << 20):
        pass


def test_a_worker_that_cannot_start_is_an_error(tmp_path, big):
    """With `ulimit -n 16` the second worker could not fork and rotcli hung at exit."""
    resource = pytest.importorskip("resource")
    src = big

    def few_files():
        resource.setrlimit(resource.RLIMIT_NOFILE, (16, 16))

    proc = subprocess.run(_argv() + ["transform", str(src), "--opk", "1", "2", "3", "-o",
                                     str(tmp_path / "out.csv")], preexec_fn=few_files,
                          capture_output=True, text=True, timeout=60,
                          env=_env(ROTCLI_ENGINE="numpy"))   # the engine that forks workers
    assert proc.returncode == 1, proc.stderr
    assert proc.stderr == (f"rotcli: error: {src}: cannot start a worker process: "
                           "Too many open files\n")
    assert list(tmp_path.iterdir()) == []


def _children(pid: int) -> list[int]:
    try:
        text = Path(f"/proc/{pid}/task/{pid}/children").read_text()
    except OSError:
        return []
    return [int(c) for c in text.split()]


def _started(pid: int):
    try:
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[19]
    except (OSError, IndexError):
        return None


def _alive(child) -> bool:
    """Whether that very process (not a later one with its pid) still runs."""
    pid, started = child
    try:
        fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    except OSError:
        return False
    return fields[0] != "Z" and fields[19] == started
