"""Shared by the benchmark scripts: the rotcli to time, and one command run as a
child with its wall time and peak RSS (not collected by pytest)."""

from __future__ import annotations

import argparse
import json
import os
import shutil
import statistics
import subprocess
import sys
import textwrap

__all__ = ["measure", "rotcli_script", "pose_bench_arguments", "run_interleaved", "print_table"]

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


def pose_bench_arguments(doc: str) -> argparse.Namespace:
    """``--rows``, ``--repeat`` and ``--keep-data`` of the pose benchmarks."""
    ap = argparse.ArgumentParser(description=doc.splitlines()[0])
    ap.add_argument("--rows", type=int, default=1_000_000)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--keep-data", default=None, help="directory to keep the files in")
    return ap.parse_args()


def run_interleaved(jobs: dict[str, list[str]], repeat: int) -> dict[str, list[dict]]:
    """:func:`measure` of every job, ``repeat`` rounds interleaved so that drift hits all alike."""
    results: dict[str, list[dict]] = {name: [] for name in jobs}
    for _ in range(repeat):
        for name, cmd in jobs.items():
            results[name].append(measure(cmd))
    return results


def print_table(results: dict[str, list[dict]], rows: int, base: str, unit: str = "poses") -> None:
    """Median and minimum wall time, throughput, peak RSS and the speed-up over ``base``."""
    med = {name: statistics.median(r["wall"] for r in runs) for name, runs in results.items()}
    print(f"\n{'':16} {'median s':>9} {'min s':>7} {'M ' + unit + '/s':>10} {'peak RSS MB':>12} "
          f"{'speed-up':>9}")
    for name, runs in results.items():
        peak = max(r["peak_mb"] for r in runs)
        print(f"{name:16} {med[name]:9.2f} {min(r['wall'] for r in runs):7.2f} "
              f"{rows / med[name] / 1e6:10.2f} {peak:12.0f} {med[base] / med[name]:8.2f}x")
