"""Shared by the benchmark scripts: run one command as a child and report its
wall time and peak RSS (not collected by pytest)."""

from __future__ import annotations

import json
import subprocess
import sys
import textwrap

__all__ = ["measure"]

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
