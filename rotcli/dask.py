"""Similarity transforms on dask arrays and dask dataframes, lazily (extra ``rotcli[dask]``).

The vectorised core (:meth:`rotcli.Similarity.apply`) runs per block
(``map_blocks``) or per partition (``map_partitions``); nothing is computed
until you ask dask for it.  The blocks see exactly what a numpy call would, so
the numbers are those of ``similarity.apply`` on the whole array.

Examples
--------
>>> import dask.array as da, numpy as np, rotcli
>>> from rotcli.dask import apply_to_array
>>> sim = rotcli.Similarity(rotcli.Rotation.from_opk([0, 0, 90]), translation=(10, 0, 0))
>>> pts = da.from_array(np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]), chunks=(1, 3))
>>> lazy = apply_to_array(sim, pts)
>>> lazy.compute().round(12) + 0.0
array([[10.,  1.,  0.],
       [ 9.,  0.,  0.]])
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

try:
    import dask.array as _da
except ImportError:   # pragma: no cover - exercised by a test that hides dask
    raise ImportError("rotcli.dask needs dask: pip install 'rotcli[dask]'") from None

__all__ = ["apply_to_array", "apply_to_dataframe"]


def _apply_block(block: np.ndarray, similarity, inverse: bool) -> np.ndarray:
    with np.errstate(invalid="ignore", over="ignore"):
        return similarity.apply(block, inverse=inverse)


def apply_to_array(similarity, points, *, inverse: bool = False):
    """``X = T + s·R·x`` (or the inverse) on a dask array of points, lazily.

    Parameters
    ----------
    similarity : rotcli.Similarity
    points : dask.array.Array or array-like, shape (N, 3) or (N, 2)
        Chunks along the point axis are kept; the coordinate axis is put in
        one chunk if it is not.
    inverse : bool
        ``x = Rᵀ·(X − T)/s``.

    Returns
    -------
    dask.array.Array of float64, same shape and point chunks.

    Examples
    --------
    >>> import dask.array as da, rotcli
    >>> sim = rotcli.Similarity(rotcli.Rotation.from_opk([0, 0, 0]), scale=2.0)
    >>> apply_to_array(sim, da.ones((4, 3), chunks=2)).sum().compute()
    np.float64(24.0)
    """
    arr = _da.asarray(points).astype(np.float64)
    if arr.ndim != 2 or arr.shape[1] not in (2, 3):
        raise ValueError(f"points: expected shape (N, 3) or (N, 2), got shape {arr.shape}")
    if arr.numblocks[1] != 1:
        arr = arr.rechunk({1: -1})
    return arr.map_blocks(_apply_block, similarity, inverse, dtype=np.float64)


def _apply_partition(part, similarity, columns, inverse):
    out = part.copy()
    values = part[list(columns)].to_numpy(dtype=np.float64)
    new = _apply_block(values, similarity, inverse)
    for j, name in enumerate(columns):
        out[name] = new[:, j]
    return out


def apply_to_dataframe(similarity, frame, columns: Sequence[str] = ("x", "y", "z"), *,
                       inverse: bool = False):
    """The similarity on the coordinate ``columns`` of a dask dataframe, lazily.

    Every other column passes through; the coordinate columns become float64.

    Examples
    --------
    >>> import dask.dataframe as dd, pandas as pd, rotcli
    >>> df = dd.from_pandas(pd.DataFrame({"id": ["a", "b"], "x": [1.0, 2.0], "y": [0.0, 0.0],
    ...                                   "z": [5.0, 6.0]}), npartitions=2)
    >>> sim = rotcli.Similarity(rotcli.Rotation.from_opk([0, 0, 0]), translation=(1, 2, 3))
    >>> apply_to_dataframe(sim, df).compute().to_dict("list")
    {'id': ['a', 'b'], 'x': [2.0, 3.0], 'y': [2.0, 2.0], 'z': [8.0, 9.0]}
    """
    columns = tuple(columns)
    if len(columns) not in (2, 3):
        raise ValueError(f"columns: expected 2 or 3 names, got {columns!r}")
    missing = [c for c in columns if c not in frame.columns]
    if missing:
        raise ValueError(f"columns not in the dataframe: {', '.join(map(str, missing))}")
    # dask infers the result's meta by running the function on its sample partition
    return frame.map_partitions(_apply_partition, similarity, columns, inverse)
