"""Shared by the benchmark scripts: the rotcli to time, and one command run as a
child with its wall time and peak RSS (not collected by pytest)."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import textwrap

__all__ = ["measure", "rotcli_script"]

def rotcli_script() -> str:
    """The ``rotcli`` console script beside this interpreter (what a venv user runs), else
    the one on PATH -- which may be a wrapper (pyenv's shims: a bash script, ~0.1 s a run)."""
    beside = os.path.join(os.path.dirname(sys.executable), "rotcli")
    if os.path.exists(beside):
        return beside
    found = shutil.which("rotcli")
    if found is None:
        raise SystemExit("no rotcli script beside sys.executable or on PATH (pip install -e .)")
    return found


# Runs one command as its child and reports its wall time and peak RSS.
MEASURE = textwrap.dedent("""\
    import json, resource, subprocess, sys, time
    t0 = time.perf_counter()
    rc = subprocess.run(sys.argv[1:]).returncode
    wall = time.perf_counter() - t0
    peak = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss   # KiB on Linux
    print(json.dumps({"rc": rc, "wall": wall, "peak_mb": peak / 1024}))
""")


def measure(cmd: list[str]) -> dict:
    """``{"rc", "wall", "peak_mb"}`` of ``cmd`` run as a child; exits on failure."""
    res = subprocess.run([sys.executable, "-c", MEASURE, *cmd], capture_output=True, text=True)
    if res.returncode != 0:
        raise SystemExit(f"measuring {cmd} failed:\n{res.stderr}")
    info = json.loads(res.stdout.strip().splitlines()[-1])
    if info["rc"] != 0:
        raise SystemExit(f"{cmd} exited with {info['rc']}:\n{res.stderr}")
    return info
