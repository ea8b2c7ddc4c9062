"""Quantisation of LAS/LAZ coordinates: 32-bit integers, a scale and an offset per axis.

Conventions
-----------
- A coordinate ``x`` is stored as ``X = round((x − offset) / scale)``, a signed
  32-bit integer (ASPRS LAS 1.4 R15, §2.4): it fits when
  ``−2³¹ ≤ X ≤ 2³¹ − 1``.
- :func:`choose_offset` picks, for output bounds ``[lo, hi]``, their centre
  rounded to a multiple of ``10⁶·scale`` (1000 m at 1 mm), or the exact centre
  if the rounded one does not hold the bounds; None when no offset does.
- :func:`estimated_offsets` estimates the output bounds by the transformed
  8 corners of the header's bounding box (exact for an affine transform when
  the header is right) and keeps the header's offsets if those fit.
"""

from __future__ import annotations

import numpy as np

__all__ = ["I32", "fits", "choose_offset", "estimated_offsets"]

#: The range of a LAS coordinate integer.
I32 = (-(2 ** 31), 2 ** 31 - 1)


def fits(lo, hi, scales, offsets) -> bool:
    """Whether the bounds [lo, hi] fit the 32-bit integers with these scales and offsets.

    Examples
    --------
    >>> fits([0, 0, 0], [2000.0, 1, 1], np.array([0.001] * 3), np.zeros(3))
    True
    >>> fits([0, 0, 0], [3e6, 1, 1], np.array([0.001] * 3), np.zeros(3))
    False
    """
    qlo = np.round((np.asarray(lo) - offsets) / scales)
    qhi = np.round((np.asarray(hi) - offsets) / scales)
    return bool(np.all(qlo >= I32[0]) and np.all(qhi <= I32[1]))


def choose_offset(lo, hi, scales) -> np.ndarray | None:
    """An offset with which [lo, hi] fits the 32-bit integers, or None if none does.

    Examples
    --------
    >>> choose_offset([-4200500.0, 0, 0], [-4199500.0, 1, 1], np.array([0.001] * 3)).tolist()
    [-4200000.0, 0.0, 0.0]
    """
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    if not (np.all(np.isfinite(lo)) and np.all(np.isfinite(hi))):
        return None
    centre = (lo + hi) / 2
    step = scales * 1e6
    offsets = np.round(centre / step) * step
    for candidate in (offsets, centre):
        if fits(lo, hi, scales, candidate):
            return candidate
    return None


def estimated_offsets(header, transform, scales) -> np.ndarray:
    """The header's offsets if the transformed corners of its bounding box fit with them,
    else offsets chosen for those corners (the header's again when none fit: measured later)."""
    offsets = np.asarray(header.offsets, float)
    corners = np.array([[(header.mins, header.maxs)[(i >> a) & 1][a] for a in range(3)]
                        for i in range(8)], float)
    with np.errstate(all="ignore"):
        est = transform(corners)
    est = np.asarray(getattr(est, "values", est), float)
    if est.shape != (8, 3) or not np.all(np.isfinite(est)):
        return offsets
    lo, hi = est.min(axis=0), est.max(axis=0)
    if fits(lo, hi, scales, offsets):
        return offsets
    chosen = choose_offset(lo, hi, scales)
    return offsets if chosen is None else chosen


