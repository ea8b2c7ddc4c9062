"""Start-up cost of one-shot commands, side by side with `python -c "import numpy"`.

Run: python tests/bench/bench_startup.py [RUNS]

Prints the median, minimum and maximum wall-clock time of RUNS (default 20)
runs of each command, interleaved so that machine noise hits all alike, and
checks that the conversion imported neither pyproj nor rich.  The commands: a
conversion through the ``rotcli`` script and ``python -m rotcli``, and
``rotcli transform`` of a 3-line CSV file (start-up plus the point-file path).

The ``rotcli`` script is the one beside ``sys.executable`` (this venv's), not
the first on PATH: a pyenv shim found there is a bash script that adds its own
tens of milliseconds.

Bytecode: with ``PYTHONDONTWRITEBYTECODE`` set (as on some CI and sandbox
machines) an editable install never gets ``.pyc`` files, so every run compiles
rotcli's sources again, while numpy's installed ``.pyc`` files are still used.
The table is then printed twice: as the environment runs it, and with a
bytecode cache (``PYTHONPYCACHEPREFIX`` in a temporary directory, filled by the
warm-up run; the numpy baseline runs under the same condition), which is what
an installed rotcli costs.

BLAS threads: the CLI sets ``OPENBLAS_NUM_THREADS=1`` (unless set) before numpy
loads (:mod:`rotcli.cli`), while a plain ``import numpy`` starts OpenBLAS's
threads, which busy-wait and, on a 2-core machine, slow the very start-up they
belong to.  So numpy is also timed with one BLAS thread, the like-for-like
base of the last column; the issue's ratio is the one against the plain line.
"""

from __future__ import annotations

import os
import statistics
import subprocess
import sys
import tempfile
import time

from benchutil import rotcli_script


def timed(cmd: list[str], env: dict | None = None, extra: dict | None = None) -> float:
    """Wall time of ``cmd`` under ``env`` (None: this one), ``extra`` added unless set."""
    if extra:
        env = dict(os.environ if env is None else env)
        for key, value in extra.items():
            env.setdefault(key, value)
    start = time.perf_counter()
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, env=env)
    return time.perf_counter() - start


def main() -> None:
    runs = int(sys.argv[1]) if len(sys.argv) > 1 else 20
    rotcli = rotcli_script()
    with tempfile.TemporaryDirectory(prefix="bench_startup_") as tmp:
        run_all(runs, rotcli, tmp)


def run_all(runs: int, rotcli: str, tmp: str) -> None:
    points = os.path.join(tmp, "p.csv")
    with open(points, "w") as f:
        f.write("x,y,z\n1,2,3\n4,5,6\n7,8,9\n")
    commands = {
        'python -c "import numpy"': [sys.executable, "-c", "import numpy"],
        "rotcli convert --opk 1 2 3 --to quat": [rotcli, "convert", "--opk", "1", "2", "3",
                                                 "--to", "quat"],
        "python -m rotcli convert --opk 1 2 3 --to quat": [sys.executable, "-m", "rotcli",
                                                           "convert", "--opk", "1", "2", "3",
                                                           "--to", "quat"],
        "rotcli transform p.csv (3 lines) ... -o out.csv": [
            rotcli, "transform", points, "--opk", "1.2", "-0.7", "35.5", "--translation",
            "-500000", "-4250000", "0", "--precision", "6", "-o", os.path.join(tmp, "out.csv")],
    }
    plain, one_blas = 'python -c "import numpy"', 'python -c "import numpy", 1 BLAS thread'
    commands = {plain: commands[plain], one_blas: commands[plain],
                **{k: v for k, v in commands.items() if k != plain}}
    extras = {one_blas: {"OPENBLAS_NUM_THREADS": "1"}}
    print(f"rotcli script: {rotcli}")
    conditions = {"as this environment runs them": None}
    if os.environ.get("PYTHONDONTWRITEBYTECODE"):
        cached = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
        cached["PYTHONPYCACHEPREFIX"] = os.path.join(tmp, "pycache")
        conditions = {"as this environment runs them (PYTHONDONTWRITEBYTECODE: no .pyc written, "
                      "an editable rotcli compiled on every run)": None,
                      "with a bytecode cache (PYTHONPYCACHEPREFIX, as an installed rotcli)":
                      cached}
    times = {(cond, name): [] for cond in conditions for name in commands}
    for env in conditions.values():
        for name, cmd in commands.items():
            timed(cmd, env, extras.get(name))  # warm the file cache (and the bytecode cache)
    for _ in range(runs):
        for cond, env in conditions.items():
            for name, cmd in commands.items():
                times[cond, name].append(timed(cmd, env, extras.get(name)))
    for cond in conditions:
        base = statistics.median(times[cond, plain])
        base1 = statistics.median(times[cond, one_blas])
        print(f"\n{runs} runs each, {cond}:")
        print(f"{'command':50s} {'median ms':>10s} {'min ms':>8s} {'max ms':>8s} "
              f"{'vs numpy':>9s} {'vs 1-thread':>12s}")
        for name in commands:
            values = times[cond, name]
            med = statistics.median(values)
            print(f"{name:50s} {med * 1e3:10.1f} {min(values) * 1e3:8.1f} "
                  f"{max(values) * 1e3:8.1f} {med / base:8.2f}x {med / base1:11.2f}x")
    print()
    probe = subprocess.run(
        [sys.executable, "-c",
         "import sys, io, contextlib\n"
         "from rotcli.cli.main import main\n"
         "with contextlib.redirect_stdout(io.StringIO()):\n"
         "    main(['convert', '--opk', '1', '2', '3', '--to', 'quat'])\n"
         "print('pyproj' in sys.modules, 'rich' in sys.modules, 'rotcli.io' in sys.modules)"],
        check=True, capture_output=True, text=True)
    pyproj, rich, io_layer = probe.stdout.split()
    print(f"imported on that path: pyproj={pyproj} rich={rich} rotcli.io={io_layer}")
    probe = subprocess.run(
        [sys.executable, "-c",
         "import sys\n"
         "from rotcli.cli.main import main\n"
         f"main(['transform', {points!r}, '--opk', '1', '2', '3', '-o', {points + '.out'!r}])\n"
         "print(*(name in sys.modules for name in "
         "('rotcli.io.las', 'laspy', 'pyproj', 'rich')))"],
        check=True, capture_output=True, text=True)
    las, laspy, pyproj, rich = probe.stdout.split()
    print(f"imported by transform of a CSV: rotcli.io.las={las} laspy={laspy} pyproj={pyproj} "
          f"rich={rich}")


if __name__ == "__main__":
    main()
