"""The command-line interface: the only layer that imports click and rich."""

import os

# The CLI's linear algebra is 3×3 to 7×7: BLAS threads could only spin.  OpenBLAS
# starts them when numpy loads and they busy-wait for a while, taking a core from
# start-up and from the engine's threads (measured on 2 cores: `rotcli transform`
# of 1 M points spends 0.20 s before its first chunk, 0.15 s with one BLAS thread).
# Set here, before anything imports numpy (`import rotcli` does not); the library
# leaves it alone, and a value the user set wins.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
