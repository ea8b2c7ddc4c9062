"""rotcli: the rotations of photogrammetry and surveying, exact and vectorised.

Conventions (the full text is in :mod:`rotcli.math.opk` and
:mod:`rotcli.math.quaternion`): ``R = R_Ω·R_Φ·R_Κ``; forward ``X = T + s·R·x``,
inverse ``x = Rᵀ·(X − T)/s``; quaternions scalar first (q0), Hamilton algebra,
``R = M(q)``; angles in degrees unless told otherwise (``rad``, ``gon``).

Examples
--------
>>> import rotcli
>>> r = rotcli.Rotation.from_opk([10.0, 20.0, 30.0])
>>> r.as_quat().round(6)
array([0.943714, 0.127679, 0.144878, 0.268536])

The math modules (with numpy), the point-file layer (:mod:`rotcli.io`) and
the geodesy layer (:mod:`rotcli.geodesy`, pyproj) load on first use of one of
their names, so ``import rotcli`` costs less than importing numpy and a
command loads only what it runs.
"""

from __future__ import annotations

from rotcli.startup import guard_cli_startup

guard_cli_startup()   # first: Ctrl-C while rotcli (the command) starts is quiet


from rotcli.lazy import lazy_attributes  # noqa: E402
from rotcli.errors import DataError, GimbalLockWarning, RenormalizedWarning, RotcliError, RotcliWarning
from rotcli.math import __all__ as _math_all   # (rotcli.math loads its modules on first use)

__version__ = "0.1.0"

# Names served lazily: name -> module that defines it (the pure math API of
# rotcli.math.__all__ too: numpy and the math modules load on first use).
_LAZY = {
    **{name: "rotcli.math" for name in _math_all},
    "fit_similarity": "rotcli.math.fit",
    "SimilarityFit": "rotcli.math.fit",
    "fit_plane_similarity": "rotcli.math.fit2d",
    "PlaneFit": "rotcli.math.fit2d",
    "similarity_statistics": "rotcli.math.fitstats",
    "plane_statistics": "rotcli.math.fitstats",
    "FitStatistics": "rotcli.math.fitstats",
    "Helmert": "rotcli.math.helmert",
    "HelmertRates": "rotcli.math.helmert",
    "Convention": "rotcli.math.helmert",
    "Affine": "rotcli.math.affine",
    "parse_proj": "rotcli.io.projstring",
    "to_proj": "rotcli.io.projstring",
    "process_points": "rotcli.io",
    "read_points": "rotcli.io",
    "PointFileOptions": "rotcli.io",
    "ColumnEdit": "rotcli.io",
    "RowResult": "rotcli.io",
    "read_params": "rotcli.io.params",
    "write_params": "rotcli.io.params",
    "Params": "rotcli.io.params",
    "Poses": "rotcli.math.pose",
    "read_poses": "rotcli.io.poses",
    "write_poses": "rotcli.io.poses",
    "PoseOptions": "rotcli.io.poses",
    "POSE_FORMATS": "rotcli.io.poses",
}

__all__ = [
    "__version__",
    "DataError",
    "GimbalLockWarning",
    "RenormalizedWarning",
    "RotcliError",
    "RotcliWarning",
    *_LAZY,
]


__getattr__, __dir__ = lazy_attributes(__name__, _LAZY)
