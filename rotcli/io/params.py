"""The JSON parameter file of SPEC §5: one similarity ``X = T + s·R·x``.

Conventions
-----------
- ``matrix`` (row-major 3×3) is authoritative; ``translation`` defaults to
  zeros, ``scale`` to 1.
- ``opk`` + ``units``, ``quaternion`` (q0 first) and ``axis_angle``
  (``[ax, ay, az, angle]`` in ``units``) are written for people; when present
  on reading they must agree with ``matrix`` to :data:`AGREEMENT_TOLERANCE`
  (elements of the matrices they give), else it is an error.
- ``rmse``, ``max_residual``, ``points`` and the fit statistics
  (``rmse_horizontal``, ``rmse_vertical``, ``sigma0``, ``redundancy``, ``std``,
  ``outlier_k``, ``outliers``), written by ``rotcli fit``, are read and
  ignored. Any other key is an error: a typo must not pass silently.
- Strict JSON, bounded: at most :data:`MAX_BYTES` (1 MiB) and
  :data:`MAX_DEPTH` levels of nesting (``--params /dev/zero`` fails at once);
  a key given twice, ``NaN``/``Infinity``, numbers written as strings
  (``"1.0"``), booleans where numbers belong and numbers too large for a
  float (a 400-digit integer) are errors.

Glossary
--------
Params
    The similarity read from or written to a parameter file.
"""

from __future__ import annotations

import json
import math
import re
from pathlib import Path

import numpy as np

from rotcli.errors import DataError
from rotcli.math.forms import FORMS, FormOptions, from_matrices, to_matrices
from rotcli.math.rotation import Rotation, Similarity
from rotcli.math.units import AngleUnit
from rotcli.record import field, record

__all__ = ["FORMAT_VERSION", "AGREEMENT_TOLERANCE", "MAX_BYTES", "MAX_DEPTH", "Params",
           "read_params", "params_to_json", "write_params"]

FORMAT_VERSION = 1
#: Largest element difference between ``matrix`` and the matrix of ``opk`` etc.
AGREEMENT_TOLERANCE = 1e-6
#: Largest parameter file read (bytes); real ones are under 2 KB.
MAX_BYTES = 1 << 20
#: Deepest nesting of arrays and objects accepted (a parameter file needs 3).
MAX_DEPTH = 16
_STRING = re.compile(r'"(?:[^"\\]|\\.)*"')
_NOT_BRACKET = re.compile(r"[^\[\]{}]+")

#: The forms written for people, by their key (from the form registry: ``params_key``).
_FORM_KEYS = {f.params_key: f for f in FORMS.values() if f.params_key}
_KNOWN = {"rotcli", "matrix", "translation", "scale", "units", *_FORM_KEYS}
#: Written by ``rotcli fit`` for people (its statistics); read and ignored.
_IGNORED = {"rmse", "max_residual", "points", "rmse_horizontal", "rmse_vertical", "sigma0",
            "redundancy", "std", "outlier_k", "outliers"}


@record
class Params:
    """A similarity with the extras a parameter file may carry.

    Examples
    --------
    >>> p = Params(Similarity(Rotation.from_opk([0, 0, 90])))
    >>> p2 = Params.from_json(params_to_json(p), source="p.json")
    >>> bool(np.allclose(p2.similarity.rotation.as_matrix(), p.similarity.rotation.as_matrix()))
    True
    """

    similarity: Similarity
    extras: dict = field(default_factory=dict)  # rmse, max_residual, points (written by fit)

    @classmethod
    def from_json(cls, text: str, *, source: str) -> "Params":
        _check_depth(text, source)

        def no_constant(name):
            raise DataError(f"not valid JSON: {name} is not a number JSON has", source=source)

        def one_each(pairs):
            seen = {}
            for key, value in pairs:
                if key in seen:
                    raise DataError(f"key {_short(key)} appears twice", source=source)
                seen[key] = value
            return seen

        try:
            data = json.loads(text, object_pairs_hook=one_each, parse_constant=no_constant,
                              parse_int=_int)
        except json.JSONDecodeError as err:
            raise DataError(f"not valid JSON: {err.msg}", source=source, line=err.lineno) from None
        return cls.from_dict(data, source=source)

    @classmethod
    def from_dict(cls, data, *, source: str) -> "Params":
        if not isinstance(data, dict):
            raise DataError("a parameter file holds one JSON object", source=source)
        unknown = sorted(set(data) - _KNOWN - _IGNORED)
        if unknown:
            raise DataError(f"unknown key {unknown[0]!r} (known: {', '.join(sorted(_KNOWN | _IGNORED))})",
                            source=source)
        if data.get("rotcli") != FORMAT_VERSION or not _is_number(data.get("rotcli")):
            raise DataError(f"'rotcli' must be {FORMAT_VERSION} (the format version), "
                            f"got {_short(data.get('rotcli'))}", source=source)
        if "matrix" not in data:
            raise DataError("'matrix' is missing (it is the authoritative rotation)", source=source)
        matrix = _numbers(data["matrix"], (3, 3), "matrix", source)
        rotation = Rotation.from_matrix(matrix, source=f"{source}: 'matrix'")
        translation = _numbers(data.get("translation", [0.0, 0.0, 0.0]), (3,), "translation", source)
        scale = _numbers(data.get("scale", 1.0), (), "scale", source)
        if not float(scale) > 0:
            raise DataError(f"'scale' must be positive, got {float(scale)!r}", source=source)
        units = data.get("units", "deg")
        try:
            if not isinstance(units, str):
                raise ValueError(units)
            units = AngleUnit(units)
        except ValueError:
            raise DataError("'units' must be one of " + ", ".join(u.value for u in AngleUnit)
                            + f", got {_short(units)}", source=source) from None
        _agree(rotation, data, units, source)
        extras = {k: data[k] for k in _IGNORED if k in data}
        try:
            return cls(Similarity(rotation, translation, float(scale)), extras)
        except DataError as err:   # a scale whose inverse overflows
            raise err.located(source=source) from None


def _int(text: str):
    """JSON integers: exact when small, else a float (inf when too large: refused later)."""
    return int(text) if len(text) <= 20 else float(text)


def _short(value, limit: int = 60) -> str:
    text = repr(value)
    return text if len(text) <= limit else text[:limit] + "…"


def _check_depth(text: str, source: str) -> None:
    """Refuse nesting deeper than MAX_DEPTH before the JSON parser recurses into it."""
    depth = 0
    for ch in _NOT_BRACKET.sub("", _STRING.sub("", text)):
        depth += 1 if ch in "[{" else -1
        if depth > MAX_DEPTH:
            raise DataError(f"nested deeper than {MAX_DEPTH} levels: not a parameter file",
                            source=source)


def _is_number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _fits(value, shape) -> bool:
    if not shape:
        return _is_number(value)
    return (isinstance(value, list) and len(value) == shape[0]
            and all(_fits(v, shape[1:]) for v in value))


def _numbers(value, shape, key, source) -> np.ndarray:
    """The value of ``key`` as a float array of ``shape``: JSON numbers only, all finite."""
    if not _fits(value, shape):
        what = {(): "a number", (3,): "a list of 3 numbers", (4,): "a list of 4 numbers",
                (3, 3): "3 lists of 3 numbers"}.get(shape, f"numbers of shape {shape}")
        raise DataError(f"'{key}' must be {what} (not strings or booleans), got {_short(value)}",
                        source=source)
    arr = np.array(value, dtype=np.float64)
    if not np.all(np.isfinite(arr)):
        raise DataError(f"'{key}' holds a number that is not finite (or too large for a float)",
                        source=source)
    return arr


def _agree(rotation: Rotation, data: dict, units: AngleUnit, source: str) -> None:
    matrix = rotation.as_matrix()
    options = FormOptions(units=units)
    for key, form in _FORM_KEYS.items():
        if key not in data:
            continue
        values = _numbers(data[key], (form.width,), key, source)
        other = to_matrices(form, values[None, :], options, source=f"{source}: '{key}'")[0]
        diff = float(np.max(np.abs(other - matrix)))
        if diff > AGREEMENT_TOLERANCE:
            raise DataError(f"'{key}' disagrees with 'matrix' (largest element difference "
                            f"{diff:.3g}); 'matrix' is authoritative: fix or remove '{key}'",
                            source=source)


def read_params(path: str | Path) -> Params:
    """Read a parameter file (SPEC §5).

    Raises DataError naming the file for unreadable files, bad JSON, unknown
    keys, a non-rotation matrix or disagreeing human-readable forms.
    """
    source = str(path)
    try:
        with open(path, "rb") as fh:
            raw = fh.read(MAX_BYTES + 1)   # bounded: /dev/zero or a huge file fail at once
    except OSError as err:
        raise DataError(f"cannot read parameter file: {err.strerror}", source=source) from None
    if len(raw) > MAX_BYTES:
        raise DataError(f"larger than {MAX_BYTES >> 20} MiB: not a parameter file", source=source)
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError:
        raise DataError("parameter file is not UTF-8 text", source=source) from None
    return Params.from_json(text, source=source)


def params_to_json(params: Params, units: AngleUnit | str = AngleUnit.DEG, *,
                   extras: dict | None = None) -> str:
    """The parameter file text: every form of the rotation, full precision."""
    units = AngleUnit(units)
    sim = params.similarity
    rot = sim.rotation
    data = {
        "rotcli": FORMAT_VERSION,
        "matrix": rot.as_matrix().tolist(),
        "translation": sim.translation.tolist(),
        "scale": sim.scale,
    }
    matrices = np.reshape(rot.as_matrix(), (-1, 3, 3))
    for key, form in _FORM_KEYS.items():
        data[key] = from_matrices(form, matrices, FormOptions(units=units))[0][0].tolist()
        if key == "opk":
            data["units"] = units.value
    data.update(params.extras)
    if extras:
        data.update(extras)
    for key, value in data.items():
        if not all(math.isfinite(v) for v in np.ravel(value) if _is_number(v)):
            # JSON has no NaN; rotcli's own reader would refuse the file
            raise DataError(f"'{key}' is not finite: no parameter file is written")
    # One key per line, each value compact: a 3×3 matrix reads as three rows.
    lines = [f"  {json.dumps(key)}: {_compact(value)}" for key, value in data.items()]
    return "{\n" + ",\n".join(lines) + "\n}\n"


def _compact(value) -> str:
    value = _no_negative_zero(value)
    if isinstance(value, list) and value and isinstance(value[0], list):
        return "[" + ", ".join(json.dumps(row) for row in value) + "]"
    return json.dumps(value)


def _no_negative_zero(value):
    """Floats with -0.0 turned into 0.0 (no written number is a negative zero)."""
    if isinstance(value, float):
        return value + 0.0
    if isinstance(value, list):
        return [_no_negative_zero(v) for v in value]
    return value


def write_params(path: str | Path, params: Params, units: AngleUnit | str = AngleUnit.DEG, *,
                 extras: dict | None = None) -> None:
    """Write a parameter file atomically (temporary file, then rename)."""
    from rotcli.io.atomic import atomic_output  # the shared atomic writer of the io layer

    with atomic_output(path) as fh:
        fh.write(params_to_json(params, units, extras=extras).encode("utf-8"))
