"""PROJ strings in and out: ``+proj=helmert``, ``+proj=molobadekas``, ``+proj=affine``.

Pure text: PROJ itself (pyproj) is never imported here; the tests use
pyproj's ``Transformer.from_pipeline`` and ``cct`` as the oracle.

Conventions
-----------
Reading (:func:`parse_proj`) follows PROJ's own definitions
(``src/transformations/helmert.cpp``, ``affine.cpp``), but strictly:

- tokens are ``+key=value`` or ``+key`` (the ``+`` is optional, spaces around
  ``=`` are allowed); a pipeline (``+proj=pipeline +step …``) must hold
  exactly one step, optionally ``+inv``;
- every value must be a finite number where PROJ reads a number (PROJ reads
  ``+x=abc`` as 0; rotcli refuses it); an unknown, repeated or unsupported
  parameter is an error (PROJ ignores unknown ones);
- ``+proj=helmert``: ``x y z`` (m), ``rx ry rz`` (arc seconds), ``s`` (ppm),
  rates ``dx dy dz drx dry drz ds`` (per year) with ``t_epoch``, ``exact``,
  ``convention=position_vector|coordinate_frame`` (required as soon as there
  is a rotation, as in PROJ ≥ 5.2).  Without ``+exact`` the small-angle
  matrix is used, as in PROJ.  With ``theta`` (arc seconds) it is PROJ's 2-D
  Helmert: ``X = x + s·R(−θ)·x`` on the plane, ``s`` a factor (default 1);
- ``+proj=molobadekas``: as helmert without rates, plus the pivot
  ``px py pz``;
- ``+proj=affine``: ``xoff yoff zoff`` and ``s11 … s33`` (``toff``/``tscale``
  only at their neutral values: rotcli has no time coordinate).

Writing (:func:`to_proj`) gives one operation step, numbers shortest-exact:
metres as Python's ``repr``; arc seconds and ppm as the shortest decimal that
gives back the same radians (to 2 ulp) and the same scale factor
``1 + s·10⁻⁶`` (so a scale of 1.000208 is written ``+s=208``, not
``+s=207.999999999986``):

- a :class:`~rotcli.math.helmert.Helmert` as published (its convention, its
  matrix: ``+exact`` unless small-angle; ``molobadekas`` with a pivot);
- a 3-D :class:`~rotcli.math.rotation.Similarity` ``X = T + s·R·x`` as
  ``+proj=helmert +exact +convention=position_vector`` with
  ``rx, ry, rz = Ω, Φ, Κ`` of R (position vector, exact, is R_ΩΦΚ exactly)
  and ``s = (scale − 1)·10⁶`` ppm;
- a plane similarity as the 2-D helmert (``theta = −α``, ``s`` the factor);
- an :class:`~rotcli.math.affine.Affine` as ``+proj=affine``.

Examples
--------
>>> step = parse_proj("+proj=helmert +x=1 +rz=0.5 +s=2 +convention=coordinate_frame")
>>> step.inverse, step.operation.convention.value, step.operation.small_angle
(False, 'coordinate-frame', True)
>>> print(to_proj(step.operation))
+proj=helmert +x=1 +y=0 +z=0 +rx=0 +ry=0 +rz=0.5 +s=2 +convention=coordinate_frame
>>> parse_proj("+proj=helmert +x=abc")
Traceback (most recent call last):
...
rotcli.errors.DataError: --proj: +x=abc: cannot parse 'abc' as a number
"""

from __future__ import annotations

import math
import re

import numpy as np

from rotcli.errors import DataError
from rotcli.math.affine import Affine
from rotcli.math.helmert import Convention, Helmert, HelmertRates
from rotcli.math.rotation import Rotation, Similarity
from rotcli.math.units import from_radians, to_radians
from rotcli.record import record

__all__ = ["ProjStep", "parse_proj", "to_proj"]

_HELMERT = ("x", "y", "z", "rx", "ry", "rz", "s", "dx", "dy", "dz", "drx", "dry", "drz", "ds",
            "t_epoch", "theta")
_MOLOBADEKAS = ("x", "y", "z", "rx", "ry", "rz", "s", "px", "py", "pz")
_AFFINE = ("xoff", "yoff", "zoff", "toff", "tscale") + tuple(
    f"s{i}{j}" for i in (1, 2, 3) for j in (1, 2, 3))
_FLAGS = {"helmert": ("exact",), "molobadekas": ("exact",), "affine": ()}
_NUMBERS = {"helmert": _HELMERT, "molobadekas": _MOLOBADEKAS, "affine": _AFFINE}
_TEXT = {"helmert": ("convention",), "molobadekas": ("convention",), "affine": ()}
_REFUSED = {
    "towgs84": "give the parameters as +x +y +z +rx +ry +rz +s with +convention=position_vector",
    "transpose": "no longer valid in PROJ: use +convention=position_vector/coordinate_frame",
    "t_obs": "not a PROJ helmert parameter: the epoch goes with the points (--epoch)",
}


@record(frozen=True)
class ProjStep:
    """One parsed PROJ operation: the transformation and whether the step is ``+inv``."""

    operation: object   # Helmert | Similarity | Affine
    inverse: bool = False


def _tokens(text: str, source: str) -> list[tuple[str, str | None]]:
    text = re.sub(r"\s*=\s*", "=", text.strip())
    if not text:
        raise DataError("empty PROJ string", source=source)
    out = []
    for token in text.split():
        word = token[1:] if token.startswith("+") else token
        key, eq, value = word.partition("=")
        if not key:
            raise DataError(f"cannot read {token!r} as +key=value", source=source)
        out.append((key, value if eq else None))
    return out


def parse_proj(text: str, *, source: str = "--proj") -> ProjStep:
    """Read one Helmert, Molodensky–Badekas or affine step (strictly; module docstring).

    Parameters
    ----------
    text : str
        ``+proj=helmert …``, ``+proj=molobadekas …``, ``+proj=affine …`` or a
        pipeline of one such step.
    source : str
        Named in errors.

    Returns
    -------
    ProjStep

    Raises
    ------
    DataError
        Naming the offending ``+key=value``.

    Examples
    --------
    >>> s = parse_proj("+proj=pipeline +step +inv +proj=affine +xoff=10 +s11=2 +s22=2 +s33=2")
    >>> s.inverse, s.operation.offset.tolist()
    (True, [10.0, 0.0, 0.0])
    """
    tokens = _tokens(text, source)
    inverse = False
    if tokens[0] == ("proj", "pipeline"):
        steps: list[list] = []
        for key, value in tokens[1:]:
            if key == "step" and value is None:
                steps.append([])
            elif not steps:
                raise DataError(f"pipeline-wide parameter +{key} is not supported "
                                "(give it in the step)", source=source)
            else:
                steps[-1].append((key, value))
        if len(steps) != 1:
            raise DataError(f"a pipeline of {len(steps)} steps: rotcli reads one helmert, "
                            "molobadekas or affine step", source=source)
        tokens = steps[0]
        if ("inv", None) in tokens:
            inverse = True
            tokens = [t for t in tokens if t != ("inv", None)]
    proj = [v for k, v in tokens if k == "proj"]
    if len(proj) != 1 or proj[0] not in _NUMBERS:
        got = "no +proj" if not proj else "+proj=" + ", +proj=".join(map(str, proj))
        raise DataError(f"{got}: expected +proj=helmert, +proj=molobadekas or +proj=affine",
                        source=source)
    name = proj[0]
    numbers: dict[str, float] = {}
    flags: set[str] = set()
    texts: dict[str, str] = {}
    for key, value in tokens:
        if key == "proj":
            continue
        shown = f"+{key}" + ("" if value is None else f"={value}")
        if key in numbers or key in flags or key in texts:
            raise DataError(f"{shown}: +{key} is given twice", source=source)
        if key in _REFUSED:
            raise DataError(f"{shown}: {_REFUSED[key]}", source=source)
        if key in _FLAGS[name]:
            if value is not None:
                raise DataError(f"{shown}: +{key} is a flag and takes no value", source=source)
            flags.add(key)
        elif key in _TEXT[name]:
            if value is None:
                raise DataError(f"{shown}: +{key} needs a value", source=source)
            texts[key] = value
        elif key in _NUMBERS[name]:
            if value is None:
                raise DataError(f"{shown}: +{key} needs a number", source=source)
            numbers[key] = _number(value, shown, source)
        else:
            raise DataError(f"{shown}: unknown or unsupported parameter of +proj={name}",
                            source=source)
    build = {"helmert": _helmert, "molobadekas": _helmert, "affine": _affine}[name]
    return ProjStep(build(name, numbers, flags, texts, source), inverse)


def _number(value: str, shown: str, source: str) -> float:
    try:
        v = float(value)
    except ValueError:
        raise DataError(f"{shown}: cannot parse {value!r} as a number", source=source) from None
    if not math.isfinite(v):
        raise DataError(f"{shown}: expected a finite number", source=source)
    return v


def _triple(numbers: dict, keys, default=0.0) -> list[float]:
    return [numbers.get(k, default) for k in keys]


def _helmert(name, numbers, flags, texts, source):
    rotation = _triple(numbers, ("rx", "ry", "rz"))
    rates = _triple(numbers, ("drx", "dry", "drz"))
    if "theta" in numbers:
        extra = sorted(set(numbers) - {"x", "y", "theta", "s"}) + sorted(flags | set(texts))
        if extra:
            raise DataError(f"+{extra[0]}: rotcli reads the 2-D helmert (+theta) with "
                            "+x +y +s +theta only", source=source)
        scale = numbers.get("s", 1.0)
        if not scale > 0:
            raise DataError(f"+s={scale!r}: the 2-D helmert scale factor must be > 0",
                            source=source)
        rot = Rotation.from_angle(-numbers["theta"], "arcsec")
        return Similarity(rot, [numbers.get("x", 0.0), numbers.get("y", 0.0), 0.0], scale)
    rotates = any(rotation) or any(rates)
    if "convention" in texts:
        convention = {c.proj: c for c in Convention}.get(texts["convention"])
        if convention is None:
            raise DataError(f"+convention={texts['convention']}: expected position_vector or "
                            "coordinate_frame", source=source)
    elif rotates or name == "molobadekas":
        raise DataError(f"+proj={name} with rotations needs +convention=position_vector or "
                        "+convention=coordinate_frame (PROJ requires it too)", source=source)
    else:
        convention = Convention.POSITION_VECTOR   # no rotation: the convention is moot
    rate_keys = ("dx", "dy", "dz", "drx", "dry", "drz", "ds")
    has_rates = any(k in numbers for k in rate_keys)
    if "t_epoch" in numbers and not has_rates:
        raise DataError(f"+t_epoch={numbers['t_epoch']!r} without any rate (+dx … +ds)",
                        source=source)
    rate_obj = None
    if has_rates:
        if "t_epoch" not in numbers:
            raise DataError("rates (+dx … +ds) need +t_epoch (PROJ would silently use 0)",
                            source=source)
        rate_obj = HelmertRates(_triple(numbers, ("dx", "dy", "dz")),
                                to_radians(rates, "arcsec"), numbers.get("ds", 0.0))
    pivot = _triple(numbers, ("px", "py", "pz")) if name == "molobadekas" else None
    try:
        return Helmert(_triple(numbers, ("x", "y", "z")), to_radians(rotation, "arcsec"),
                       numbers.get("s", 0.0), convention, small_angle="exact" not in flags,
                       pivot=pivot, rates=rate_obj, reference_epoch=numbers.get("t_epoch")
                       if has_rates else None)
    except DataError as err:
        raise err.located(source=source) from None


def _affine(name, numbers, flags, texts, source):
    for key, neutral in (("toff", 0.0), ("tscale", 1.0)):
        if numbers.get(key, neutral) != neutral:
            raise DataError(f"+{key}={numbers[key]!r}: rotcli has no time coordinate "
                            f"(only +{key}={neutral:g} is accepted)", source=source)
    m = [[numbers.get(f"s{i}{j}", 1.0 if i == j else 0.0) for j in (1, 2, 3)] for i in (1, 2, 3)]
    try:
        return Affine(m, _triple(numbers, ("xoff", "yoff", "zoff")))
    except DataError as err:
        raise err.located(source=source) from None


# ---------------------------------------------------------------- writing


def _num(v: float) -> str:
    v = float(v) + 0.0
    return repr(int(v)) if v.is_integer() and abs(v) < 1e15 else repr(v)


def _shortest(value: float, back, ulps: int = 0) -> str:
    """The shortest decimal text t with ``back(float(t))`` within ``ulps`` units in
    the last place of ``back(value)``."""
    target = back(float(value))
    tol = ulps * np.spacing(abs(target))
    for digits in range(1, 18):
        text = f"{float(value):.{digits}g}"
        if abs(back(float(text)) - target) <= tol:
            return _num(float(text))
    return _num(value)


def _arcsec(radians) -> list[str]:
    """Arc seconds, shortest text that gives the same radians back (to 2 ulp: the
    last bit of an angle read off a matrix is rounding)."""
    return [_shortest(float(a), lambda v: float(to_radians(v, "arcsec")), 2)
            for a in np.atleast_1d(from_radians(radians, "arcsec"))]


def _ppm(v: float) -> str:
    """ppm, shortest text that gives the same scale factor 1 + s·10⁻⁶ back."""
    return _shortest(v, lambda s: 1.0 + s * 1e-6)


def _kv(keys, values) -> list[str]:
    return [f"+{k}={v}" for k, v in zip(keys, values)]


def to_proj(operation, *, epoch: float | None = None) -> str:
    """The PROJ operation step equal to ``operation`` (module docstring).

    Parameters
    ----------
    operation : Helmert, Similarity or Affine
    epoch : float, optional
        For a time-dependent Helmert: write its 7 parameters at this epoch
        (else the 15 parameters with ``+t_epoch``).

    Returns
    -------
    str
        One line, no newline.

    Raises
    ------
    DataError
        For what PROJ cannot express (a Molodensky–Badekas with rates).

    Examples
    --------
    >>> sim = Similarity(Rotation.from_opk([0, 0, 1], "arcsec"), [1, 2, 3], 1.000208)
    >>> print(to_proj(sim))
    +proj=helmert +x=1 +y=2 +z=3 +rx=0 +ry=0 +rz=1 +s=208 +convention=position_vector +exact
    """
    if isinstance(operation, Helmert):
        return _helmert_text(operation, epoch)
    if isinstance(operation, Similarity):
        return _similarity_text(operation)
    if isinstance(operation, Affine):
        keys = ["xoff", "yoff", "zoff"] + [f"s{i}{j}" for i in (1, 2, 3) for j in (1, 2, 3)]
        values = [_num(v) for v in (*operation.offset, *operation.matrix.reshape(-1))]
        return " ".join(["+proj=affine", *_kv(keys, values)])
    raise TypeError(f"cannot write {type(operation).__name__} as a PROJ string")


def _helmert_text(h: Helmert, epoch) -> str:
    if h.time_dependent and epoch is not None:
        h = h.at_epoch(epoch)
    parts = ["+proj=molobadekas" if h.pivot is not None else "+proj=helmert"]
    parts += _kv(("x", "y", "z"), map(_num, h.translation))
    parts += _kv(("rx", "ry", "rz"), _arcsec(h.rotation))
    parts.append(f"+s={_num(h.scale)}")
    if h.rates is not None:
        if h.pivot is not None:
            raise DataError("PROJ's molobadekas has no rates: give --epoch to write the "
                            "parameters at one epoch")
        parts += _kv(("dx", "dy", "dz"), map(_num, h.rates.translation))
        parts += _kv(("drx", "dry", "drz"), _arcsec(h.rates.rotation))
        parts.append(f"+ds={_num(h.rates.scale)}")
        parts.append(f"+t_epoch={_num(h.reference_epoch)}")
    if h.pivot is not None:
        parts += _kv(("px", "py", "pz"), map(_num, h.pivot))
    parts.append(f"+convention={h.convention.proj}")
    if not h.small_angle:
        parts.append("+exact")
    return " ".join(parts)


def _similarity_text(sim: Similarity) -> str:
    rot = sim.rotation
    if rot.planar:
        theta = _arcsec(-rot.as_angle("rad"))[0]
        return " ".join(["+proj=helmert", *_kv(("x", "y"), map(_num, sim.translation[:2])),
                         f"+s={_num(sim.scale)}", f"+theta={theta}"])
    # Position vector + exact is R_ΩΦΚ(rx, ry, rz): read Ω, Φ, Κ off the matrix.
    opk = rot.as_opk("rad", warn=False)
    return " ".join(["+proj=helmert", *_kv(("x", "y", "z"), map(_num, sim.translation)),
                     *_kv(("rx", "ry", "rz"), _arcsec(opk)),
                     f"+s={_ppm((sim.scale - 1.0) * 1e6)}",
                     "+convention=position_vector", "+exact"])
