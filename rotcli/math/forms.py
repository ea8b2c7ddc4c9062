"""The registry of rotation forms: one record per way of writing a rotation down.

Every place that reads or writes a rotation -- ``Rotation.from_*`` / ``as_*``,
the CLI orientation options, single-value and batch ``rotcli convert``, the
parameter file and the help texts -- goes through :func:`get_form` and the
:class:`Form` it returns, so a new form is one record here plus its tests, and
a value typed on the command line and the same value in a file row meet the
same validator (:meth:`Form.decode`).

Conventions
-----------
- A form turns rows ``(n, width)`` of numbers into rotation matrices
  ``(n, 3, 3)`` and back.  ``decode`` never raises for bad values: it marks
  them ``invalid`` (their matrix is the identity, so no NaN reaches the math)
  and explains each with a :class:`Problem`; :func:`to_matrices` raises the
  first one as a :class:`~rotcli.errors.DataError`.
- Library texts are neutral: a problem that a keyword repairs says
  ``normalize=True``; the CLI renders the same problem with ``--normalize``
  (:meth:`Problem.text`).
- Angles are read in ``units`` and written in ``out_units`` (default
  ``units``); when neither is given a form uses its own default unit
  (degrees; radians for ``rotvec``, as OpenCV and OpenSfM store them).
- numpy floating-point warnings never escape: every decode and encode runs
  under ``np.errstate`` (huge finite numbers are reported, not overflowed).

Glossary
--------
form
    A :class:`Form`: ``opk``, ``quat``, ``axis-angle``, ``matrix``,
    ``rotvec``, ``euler:SEQ`` (see :mod:`rotcli.math.euler`), ``angle``.
modifier
    A keyword a form consumes: ``units``, ``out_units``, ``scalar_last``,
    ``normalize``, ``orthonormalize`` (:attr:`Form.reads`, :attr:`Form.writes`).
locked
    Boolean mask (n,) of rows written at a gimbal lock (angles not unique).

Examples
--------
>>> import numpy as np
>>> quat = get_form("quat")
>>> quat.names()
('q0', 'q1', 'q2', 'q3')
>>> d = quat.decode(np.array([[1.0, 0, 0, 0], [0.0, 0, 0, 0]]), FormOptions())
>>> d.invalid.tolist(), d.problem(1).text()
([False, True], 'the zero quaternion is not a rotation')
>>> values, locked = get_form("opk").encode(d.matrices[:1], FormOptions())
>>> values.tolist()
[[0.0, 0.0, 0.0]]
"""

from __future__ import annotations

import warnings
from typing import Callable

import numpy as np

from rotcli.errors import DataError, GimbalLockWarning, Problem, RenormalizedWarning
from rotcli.math.units import AngleUnit
from rotcli.record import field, record

__all__ = ["Form", "Family", "FormOptions", "Problem", "Decoded", "Converted", "FORMS", "FAMILIES",
           "ALL_FORMS", "MODIFIERS", "get_form", "form_names", "form_of_columns", "to_matrices", "from_matrices",
           "convert", "register"]

#: Keywords a form may consume, and what each is for (used in "does nothing" messages).
MODIFIERS = {
    "units": "angles read or written",
    "out_units": "angles written",
    "scalar_last": "quaternions read or written",
    "normalize": "quaternions read",
    "orthonormalize": "matrices read",
}


@record(frozen=True)
class FormOptions:
    """The modifiers of one conversion (None units: each form's own default)."""

    units: AngleUnit | str | None = None
    out_units: AngleUnit | str | None = None
    scalar_last: bool = False
    normalize: bool = False
    orthonormalize: bool = False

    def read_units(self, form: "Form") -> AngleUnit:
        """The unit of the angles ``form`` reads."""
        return AngleUnit(self.units or form.default_units)

    def write_units(self, form: "Form") -> AngleUnit:
        """The unit of the angles ``form`` writes."""
        return AngleUnit(self.out_units or self.units or form.default_units)


@record
class Decoded:
    """What :meth:`Form.decode` gives: matrices (n, 3, 3), the invalid mask,
    the problem of row i, and warnings ``(mask, text, category)`` for valid rows."""

    matrices: np.ndarray
    invalid: np.ndarray
    problem: Callable[[int], Problem]
    warnings: list = field(default_factory=list)


@record(frozen=True)
class Form:
    """One rotation form: its names, width, modifiers, decoder and encoder."""

    name: str
    width: int
    columns: tuple[str, ...]                 # names written (and read)
    decode_fn: Callable                       # (values (n, w), FormOptions) -> Decoded
    encode_fn: Callable                       # (matrices, FormOptions) -> (values, locked | None)
    reads: frozenset = frozenset()            # modifiers used when reading
    writes: frozenset = frozenset()           # modifiers used when writing
    metavar: str = ""
    help: str = ""
    option: str | None = None                 # CLI option name (--opk), None for none
    also_read: tuple[tuple[str, ...], ...] = ()   # other header name sets accepted
    scalar_last_columns: tuple[str, ...] | None = None
    default_units: AngleUnit = AngleUnit.DEG
    lock_text: str | None = None              # warning for rows written at a lock
    params_key: str | None = None             # key in the parameter file (SPEC §5)
    planar: bool = False                      # a plane rotation (--angle), not in convert
    family: str | None = None                 # "euler" for euler:SEQ members

    def names(self, scalar_last: bool = False) -> tuple[str, ...]:
        """Column names written (SPEC §2), e.g. ``q0,q1,q2,q3``."""
        if scalar_last and self.scalar_last_columns:
            return self.scalar_last_columns
        return self.columns

    def header_sets(self, scalar_last: bool = False) -> tuple[tuple[str, ...], ...]:
        """Header name sets recognised when reading (without ``-c``)."""
        if scalar_last and self.scalar_last_columns:
            return (self.scalar_last_columns,)
        return (self.columns, *self.also_read)

    def decode(self, values, options: FormOptions = FormOptions()) -> Decoded:
        """Rows (n, width) → :class:`Decoded`; never raises for bad values."""
        values = np.asarray(values, dtype=np.float64).reshape(-1, self.width)
        with np.errstate(all="ignore"):
            return self.decode_fn(values, options)

    def encode(self, matrices, options: FormOptions = FormOptions()):
        """Rotation matrices (n, 3, 3) → (values (n, width), locked (n,) bool)."""
        matrices = np.asarray(matrices, dtype=np.float64).reshape(-1, 3, 3)
        with np.errstate(all="ignore"):
            values, locked = self.encode_fn(matrices, options)
        if locked is None:
            locked = np.zeros(len(matrices), dtype=bool)
        return np.reshape(values, (len(matrices), self.width)) + 0.0, locked


@record(frozen=True)
class Family:
    """Forms named ``NAME:ARG`` (``euler:ZYX``), made on demand by ``maker(arg)``;
    on the command line ``--NAME ARG V1 … Vwidth`` (``--euler SEQ A B C``)."""

    name: str
    width: int
    maker: Callable[[str], Form]
    metavar: str = ""
    help: str = ""
    option: str | None = None
    selector: str = "SEQ"


#: The fixed forms by name (members of a family are made by :func:`get_form`).
FORMS: dict[str, Form] = {}
#: Families of forms by name (``euler``).
FAMILIES: dict[str, Family] = {}
#: The forms of ``--to all``, in order.
ALL_FORMS = ("opk", "quat", "axis-angle", "matrix")


def register(record: "Form | Family") -> None:
    """Add a form (or a family of forms) to the registry."""
    (FAMILIES if isinstance(record, Family) else FORMS)[record.name] = record


def get_form(name: str) -> Form:
    """The form called ``name`` (``opk``, ``euler:ZYX``, ``euler:ros-rpy``, …).

    Raises ValueError naming the known forms.

    Examples
    --------
    >>> get_form("axis-angle").width
    4
    """
    if isinstance(name, Form):
        return name
    if name in FORMS:
        return FORMS[name]
    family, _, arg = name.partition(":")
    if family in FAMILIES and arg:
        return FAMILIES[family].maker(arg)
    raise ValueError(f"unknown rotation form {name!r}: expected one of {', '.join(form_names())}")


def form_names(*, planar: bool = False) -> list[str]:
    """Names for help texts: the fixed forms, then ``FAMILY:ARG`` for families."""
    names = [n for n, f in FORMS.items() if planar or not f.planar]
    return names + [f"{fam.name}:{fam.selector}" for fam in FAMILIES.values()]


def form_of_columns(names, *, scalar_last: bool = False):
    """The form a header names, as ``convert`` reads it: ``(form, positions)`` for the
    first fixed form whose header names all occur in ``names`` (case-insensitive),
    positions in value order; None when no form's names are all there.

    Euler sequences are not guessed (``a1,a2,a3`` does not say which sequence).

    Examples
    --------
    >>> form, where = form_of_columns(["name", "X", "Y", "Z", "QW", "QX", "QY", "QZ"])
    >>> form.name, where
    ('quat', (4, 5, 6, 7))
    >>> form_of_columns(["x", "y", "z"]) is None
    True
    """
    lower = [str(n).strip().lower() for n in names]
    for form in FORMS.values():
        if form.planar:
            continue
        for header in form.header_sets(scalar_last):
            if all(h in lower for h in header):
                return form, tuple(lower.index(h) for h in header)
    return None


def to_matrices(form: Form | str, values, options: FormOptions = FormOptions(), *,
                source: str | None = None) -> np.ndarray:
    """Decode ``values`` and raise the first problem as a DataError; warn
    (:class:`~rotcli.errors.RenormalizedWarning` …) once per kind.

    Examples
    --------
    >>> to_matrices("opk", [[0.0, 0.0, 90.0]])[0, 0].tolist()
    [0.0, -1.0, 0.0]
    >>> to_matrices("quat", [[1.0, 0, 0, 0.1]], source="q")
    Traceback (most recent call last):
    ...
    rotcli.errors.DataError: q: quaternion is not unit: norm 1.00498756 (allowed 1 ± 1e-06); use normalize=True to accept it
    """
    form = get_form(form)
    decoded = form.decode(values, options)
    if np.any(decoded.invalid):
        first = int(np.flatnonzero(decoded.invalid)[0])
        raise DataError(decoded.problem(first).text(), source=source)
    for mask, text, category in decoded.warnings:
        if np.any(mask):
            warnings.warn(text, category, stacklevel=3)
    return decoded.matrices


def from_matrices(form: Form | str, matrices, options: FormOptions = FormOptions(), *,
                  warn: bool = True):
    """Encode matrices as ``form``; warn (GimbalLockWarning) if any row is locked."""
    form = get_form(form)
    values, locked = form.encode(matrices, options)
    if warn and form.lock_text and np.any(locked):
        warnings.warn(form.lock_text, GimbalLockWarning, stacklevel=3)
    return values, locked


@record
class Converted:
    """Rows converted from one form to others: values (n, Σ widths), the
    invalid mask and problem of row i of the source, and warnings
    ``(mask, text, category)`` of valid rows (renormalised, locked)."""

    values: np.ndarray
    invalid: np.ndarray
    problem: Callable[[int], Problem]
    warnings: list


def convert(values, source: Form | str, targets, options: FormOptions = FormOptions()) -> Converted:
    """Rows of form ``source`` → the rows of each form in ``targets``, side by side.

    The one conversion path of single values and files alike.

    Examples
    --------
    >>> c = convert([[0.0, 0.0, 90.0], [1e308, 0, 0]], "opk", ["quat"])
    >>> c.values[0].round(12).tolist(), c.invalid.tolist(), c.problem(1).text()
    ([0.707106781187, 0.0, 0.0, 0.707106781187], [False, True], 'orientation: an angle is too large')
    """
    decoded = get_form(source).decode(values, options)
    parts, found = [], list(decoded.warnings)
    for target in map(get_form, targets):
        out, locked = target.encode(decoded.matrices, options)
        parts.append(out)
        if target.lock_text:
            found.append((locked, target.lock_text, GimbalLockWarning))
    valid = ~decoded.invalid
    return Converted(np.column_stack(parts), decoded.invalid, decoded.problem,
                     [(mask & valid, text, cat) for mask, text, cat in found])


# The records themselves (ΩΦΚ, quaternion, axis–angle, matrix, rotation vector,
# Euler sequences, plane angle) register on import: see rotcli.math.records.
from rotcli.math import records as _records  # noqa: E402,F401  (fills FORMS and FAMILIES)
