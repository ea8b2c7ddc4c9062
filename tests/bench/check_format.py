"""The C kernel's number texts against Python's, on at least 10^8 random doubles.

Run:  python tests/bench/check_format.py [--total N] [--seed S] [--procs P]

Draws N (default 100,000,000) doubles, in batches of 10^6, from four families
-- uniformly random bit patterns (every exponent, subnormals, nan/inf),
survey coordinates (U(-1e7, 1e7)), values with 1 to 17 significant digits at
random decimal exponents (short and tie-prone decimals), and exact ties
(k + 0.5)·10^-d -- and for each batch compares, value by value, the kernel's
text with Python's own (``PyOS_double_to_string``, the function behind
``repr`` and ``'%.Nf'``, with a negative zero written without its sign), for
the lossless mode and ``precision`` 0, 3, 6, 8, 9, 12, 16 and 17 in turn.  Prints, per mode,
how many values were compared, how many the kernel formatted itself (the rest
it hands to Python, by design) and the first mismatch, if any (then exit 1).
Not a pytest file: it takes minutes.
"""

from __future__ import annotations

import argparse
import sys
import time
from concurrent.futures import ProcessPoolExecutor

import numpy as np

# 8/9 and 16/17: where the kernel's word stores of the decimals change shape
MODES = [-1, 0, 3, 6, 8, 9, 12, 16, 17]
BATCH = 1_000_000


def batch(seed: int, family: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    if family == 0:
        return rng.integers(0, 2 ** 64, BATCH, dtype=np.uint64).view(np.float64)
    if family == 1:
        return rng.uniform(-1e7, 1e7, BATCH)
    if family == 2:
        digits = rng.integers(1, 18, BATCH)
        mant = np.floor(rng.uniform(0, 1, BATCH) * 10.0 ** digits)
        return mant * 10.0 ** rng.integers(-12, 12, BATCH) * rng.choice([-1, 1], BATCH)
    k = rng.integers(0, 10 ** 7, BATCH).astype(np.float64)
    return (k + 0.5) / 10.0 ** rng.integers(0, 10, BATCH)


def check(job):
    from rotcli.io import _kernel

    seed, mode = job
    v = batch(seed, seed % 4)
    n, slow, bad = _kernel.check_format(v.tobytes(), mode)
    return mode, n, slow, (None if bad < 0 else float(v[bad]))


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--total", type=int, default=100_000_000)
    ap.add_argument("--seed", type=int, default=20261221)
    ap.add_argument("--procs", type=int, default=2)
    args = ap.parse_args()
    batches = max(1, args.total // BATCH)
    jobs = [(args.seed + i, MODES[i % len(MODES)]) for i in range(batches)]
    totals = {m: [0, 0] for m in MODES}
    t0 = time.perf_counter()
    failed = None
    with ProcessPoolExecutor(args.procs) as pool:
        for mode, n, slow, bad in pool.map(check, jobs):
            totals[mode][0] += n
            totals[mode][1] += slow
            if bad is not None and failed is None:
                failed = (mode, bad)
    secs = time.perf_counter() - t0
    print(f"{sum(t[0] for t in totals.values()):,} doubles in {secs:.0f} s")
    for mode, (n, slow) in totals.items():
        name = "repr" if mode < 0 else f"'%.{mode}f'"
        print(f"  {name:8s} {n:12,} compared, {n - slow:12,} formatted by the kernel "
              f"({100 * (n - slow) / max(n, 1):.1f} %)")
    if failed:
        mode, v = failed
        print(f"MISMATCH: mode {mode}, value {v!r}")
        return 1
    print("every kernel text equals Python's")
    return 0


if __name__ == "__main__":
    sys.exit(main())
