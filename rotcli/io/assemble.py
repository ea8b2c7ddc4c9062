"""Assembling a chunk's output from pieces, vectorised (the numpy path's last step).

A chunk's output is the concatenation of pieces, each a ``(start, length)``
run of one source buffer: the chunk bytes, one separator byte, the formatted
numbers.  :func:`assemble_rows` lays equal-shaped rows out as one byte matrix
(cheap when lines are regular); :func:`gather` concatenates any pieces.
"""

from __future__ import annotations

import functools

import numpy as np

from rotcli.io.numtext import PAD

__all__ = ["assemble_rows", "gather", "MAX_WINDOW"]

#: Widest piece laid out as a matrix column block; wider ones use :func:`gather`
#: (linear).  Bounds the cached masks to (MAX_WINDOW+1)×MAX_WINDOW bytes each.
MAX_WINDOW = 256


@functools.lru_cache(maxsize=64)
def _left_masks(w: int) -> np.ndarray:
    """Row ``l``: the first ``l`` of ``w`` bytes are used."""
    return np.arange(w)[None, :] < np.arange(w + 1)[:, None]


@functools.lru_cache(maxsize=64)
def _right_masks(w: int) -> np.ndarray:
    """Row ``l``: the last ``l`` of ``w`` bytes are used."""
    return np.arange(w)[None, :] >= w - np.arange(w + 1)[:, None]


def assemble_rows(padded, sep, mats, kinds, cols_s, cols_l, L):
    """Output rows as one byte matrix, then keep the used bytes (row-major).

    Each piece kind becomes a block of columns: the right-aligned number
    matrices as they are, source pieces as fixed-width windows of the chunk,
    the separator as one column.  Returns None when the pieces are too uneven
    for that to be cheap (then the running-index gather is used).
    """
    n = len(cols_s[0])
    widths = []
    for kind, ln in zip(kinds, cols_l):
        if kind == "src":
            widths.append(int(ln.max()))
        elif kind == "sep":
            widths.append(1)
        else:
            widths.append(mats[kind][0].shape[1])
    total_w = sum(widths)
    if total_w * n > 3 * L + 1024 or max(widths) > MAX_WINDOW:
        return None   # (a wide piece would need a (w+1)×w mask: 1.3 GB for a 36 KB field)
    big = np.empty((n, total_w), np.uint8)
    mask = np.empty((n, total_w), bool)
    if max(widths) > PAD:   # windows near the chunk end must not run off the buffer
        padded = np.concatenate([padded, np.zeros(max(widths), np.uint8)])
    at = 0
    for kind, st, ln, w in zip(kinds, cols_s, cols_l, widths):
        if w == 0:
            continue
        blk = slice(at, at + w)
        if kind == "src" and w == 1:   # a delimiter or newline: a plain gather is cheaper
            big[:, at] = padded[st + PAD]
            np.greater(ln, 0, out=mask[:, at])
        elif kind == "src":
            big[:, blk] = np.lib.stride_tricks.sliding_window_view(padded, w)[st + PAD]
            mask[:, blk] = _left_masks(w)[np.minimum(ln, w)]
        elif kind == "sep":
            big[:, at] = sep[0]
            mask[:, at] = True
        else:
            mat = mats[kind][0]
            big[:, blk] = mat
            mask[:, blk] = _right_masks(w)[ln]   # a row gather beats a broadcast compare
        at += w
    return big[mask]


def gather(src: np.ndarray, starts: np.ndarray, lengths: np.ndarray) -> np.ndarray:
    """Concatenate ``src[s:s+l]`` for all pieces, vectorised.

    The index of every output byte is a running sum: +1 inside a piece, a jump
    at the first byte of each piece (int32: chunks are far below 2 GiB).
    """
    nz = lengths > 0
    s, ln = starts[nz], lengths[nz]
    if len(s) == 0:
        return np.empty(0, np.uint8)
    ends = np.cumsum(ln)
    step = np.ones(int(ends[-1]), np.int32)
    step[0] = s[0]
    step[ends[:-1]] = s[1:] - (s[:-1] + ln[:-1] - 1)
    return src[np.cumsum(step, dtype=np.int32)]
