"""glibc's allocator, tuned once per process for chunked streaming.

Conventions
-----------
- The engine allocates a few MiB per chunk (the chunk read, its output) and
  frees them a moment later.  With glibc's defaults, blocks over 128 KiB are
  fresh ``mmap``\\ s or the heap is trimmed back to the system between chunks,
  so every chunk's pages are faulted in again: on a 10 M-point file that was
  ~177 000 page faults and about a third of the run's time.  :func:`tune_malloc`
  keeps such blocks in the heap (``M_MMAP_THRESHOLD`` 64 MiB) and gives memory
  back only above 128 MiB free (``M_TRIM_THRESHOLD``), so the same pages are
  reused; resident memory stays bounded by what was in use at the peak.
  dask's nanny sets ``MALLOC_TRIM_THRESHOLD_=65536``, which has the same cost:
  the cluster's workers call this too.
- Not glibc (macOS, Windows, musl without ``mallopt``): nothing happens.
"""

from __future__ import annotations

__all__ = ["tune_malloc"]

_TUNED = False
M_TRIM_THRESHOLD, M_MMAP_THRESHOLD = -1, -3


def tune_malloc() -> bool:
    """Raise glibc's mmap and trim thresholds, once; True when they were set.

    Examples
    --------
    >>> isinstance(tune_malloc(), bool)
    True
    """
    global _TUNED
    if _TUNED:
        return True
    try:
        import ctypes   # here: a one-shot command never pays for it

        libc = ctypes.CDLL(None)
        mallopt = libc.mallopt
    except (OSError, AttributeError, TypeError):   # not glibc (Windows: no CDLL(None))
        return False
    mallopt(M_MMAP_THRESHOLD, 64 << 20)
    mallopt(M_TRIM_THRESHOLD, 128 << 20)
    _TUNED = True
    return True
