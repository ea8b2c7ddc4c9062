"""The orientation options of every command, built from the form registry.

One click option per form of :mod:`rotcli.math.forms` that has one
(``--opk``, ``--quat``, ``--axis-angle``, ``--matrix``, ``--euler SEQ``,
``--rotvec``, ``--angle``), plus ``--params FILE``; the modifiers
``--units``, ``--out-units``, ``--scalar-last``, ``--normalize``,
``--orthonormalize``; and the rule that an option given on the command line
must do something (:func:`refuse_unused`): which modifiers a run consumes is
read off the forms it reads and writes (:attr:`Form.reads`, :attr:`Form.writes`).

Glossary
--------
orientation
    Exactly one of the orientation options; resolved by
    :func:`orientation_from_options` through the same validator as a file row
    (:meth:`rotcli.math.forms.Form.decode`).
"""

from __future__ import annotations

import os

import click
import numpy as np
from click.core import ParameterSource

from rotcli.errors import DataError
from rotcli.math import forms
from rotcli.math.units import AngleUnit

__all__ = [
    "ORIENTATION_OPTIONS",
    "compose_options",
    "FormType",
    "orientation_options",
    "units_options",
    "repair_options",
    "given_orientations",
    "orientation_form",
    "orientation_from_options",
    "form_options_from",
    "modifiers_used",
    "refuse_unused",
    "check_stray_value",
    "one_too_many",
]

_OPTION_FORMS = {f.option.replace("-", "_"): f for f in forms.FORMS.values() if f.option}
_OPTION_FAMILIES = {fam.option.replace("-", "_"): fam for fam in forms.FAMILIES.values()}
#: Option names (click destinations) that choose the rotation: exactly one may be given.
ORIENTATION_OPTIONS = (*_OPTION_FORMS, *_OPTION_FAMILIES, "params")

_UNITS = click.Choice([u.value for u in AngleUnit], case_sensitive=False)


class FormType(click.ParamType):
    """A form name for ``--from``/``--to``: ``opk``, ``quat``, …, ``euler:SEQ``."""

    name = "form"

    def __init__(self, extra: tuple[str, ...] = ()) -> None:
        self.extra = extra

    def get_metavar(self, param, ctx=None):   # click 8.1 and 8.2 signatures
        return "[" + "|".join([*forms.form_names(), *self.extra]) + "]"

    def convert(self, value, param, ctx):
        if value in self.extra:
            return value
        try:
            form = forms.get_form(value)
        except ValueError as err:
            self.fail(f"{err}{', ' if self.extra else ''}{', '.join(self.extra)}", param, ctx)
        if form.planar:
            self.fail(f"{value!r} is a plane rotation, not a form of 3-D rotations", param, ctx)
        return form.name


def compose_options(*decorators):
    """One decorator that applies ``decorators`` in the order written (top first)."""
    def apply(func):
        for decorator in reversed(decorators):
            func = decorator(func)
        return func
    return apply


def units_options(func):
    """``--units`` (angles read and written) and ``--out-units`` (written, if different)."""
    return compose_options(
        click.option("--units", "units", type=_UNITS, default=None,
                     help="Angle unit of the angles read (and written): deg, rad, gon "
                          "(400 per turn), arcsec or mgon.  Default: deg (rad for rotation "
                          "vectors)."),
        click.option("--out-units", "out_units", type=_UNITS, default=None,
                     help="Angle unit of the angles written (default: --units)."),
    )(func)


def repair_options(func):
    """``--scalar-last``, ``--normalize``, ``--orthonormalize``."""
    return compose_options(
        click.option("--scalar-last", is_flag=True,
                     help="Quaternions are read and written as (x, y, z, w) instead of "
                          "(q0, q1, q2, q3) with q0 the scalar."),
        click.option("--normalize", is_flag=True,
                     help="Accept a quaternion of any non-zero length and normalise it."),
        click.option("--orthonormalize", is_flag=True,
                     help="Replace a matrix that is not orthonormal by the nearest rotation (SVD)."),
    )(func)


def _form_option(dest: str, record):
    width = record.width
    if getattr(record, "selector", None):          # a family: --euler SEQ A B C
        return click.option(f"--{record.option}", dest, nargs=width + 1,
                            type=(str,) + (float,) * width, default=None,
                            metavar=record.metavar, help=record.help)
    return click.option(f"--{record.option}", dest, nargs=width, type=float, default=None,
                        metavar=record.metavar, help=record.help)


def orientation_options(func):
    """The orientation options of SPEC §2 (exactly one is required where used)."""
    return compose_options(
        *(_form_option(dest, f) for dest, f in _OPTION_FORMS.items()),
        *(_form_option(dest, fam) for dest, fam in _OPTION_FAMILIES.items()),
        click.option("--params", type=click.Path(dir_okay=False), default=None, metavar="FILE",
                     help="JSON parameter file (from 'rotcli matrix --format json' or 'rotcli fit')."),
        repair_options,
        units_options,
    )(func)


def _flag(name: str) -> str:
    return "--" + name.replace("_", "-")


def given_orientations(kwargs: dict) -> list[str]:
    """The orientation options present in ``kwargs`` (click destinations)."""
    return [name for name in ORIENTATION_OPTIONS if kwargs.get(name) is not None]


def orientation_form(kwargs: dict):
    """``(flag, form, numbers)`` of the one orientation option given (form None for
    ``--params``); (None, None, None) when none is given.  Does not pop."""
    given = given_orientations(kwargs)
    if not given:
        return None, None, None
    name = given[0]
    value = kwargs[name]
    if name in _OPTION_FAMILIES:
        fam = _OPTION_FAMILIES[name]
        try:
            form = forms.get_form(f"{fam.name}:{value[0]}")
        except ValueError as err:
            raise click.BadParameter(str(err), param_hint=f"'{_flag(name)}'") from None
        return _flag(name), form, np.asarray(value[1:], dtype=np.float64)
    if name == "params":
        return "--params", None, None
    return _flag(name), _OPTION_FORMS[name], np.atleast_1d(np.asarray(value, dtype=np.float64))


def form_options_from(kwargs: dict) -> forms.FormOptions:
    """The modifiers in ``kwargs`` as :class:`~rotcli.math.forms.FormOptions` (not popped)."""
    return forms.FormOptions(units=kwargs.get("units"), out_units=kwargs.get("out_units"),
                             scalar_last=bool(kwargs.get("scalar_last")),
                             normalize=bool(kwargs.get("normalize")),
                             orthonormalize=bool(kwargs.get("orthonormalize")))


def check_stray_value(kwargs: dict) -> None:
    """``--quat 1 0 0 0 0.5``: click hands the fifth number to FILE; say that
    ``--quat`` takes 4 numbers instead of treating '0.5' as a file name."""
    flag, form, _ = orientation_form(kwargs)
    names = [kwargs.get("file"), *(kwargs.get("files") or ())]
    file = next((f for f in names if f not in (None, "-") and _is_number(f)
                 and not os.path.exists(f)), None)
    if form is None or file is None:
        return
    raise click.UsageError(f"{_takes(form)}; {file!r} is one too many")


def one_too_many(args) -> str | None:
    """For a command line such as ``--quat 1 0 0 0 -0.5`` (which click reads as an
    unknown option ``-0``) or ``matrix --opk 1 2 3 4`` (an unexpected argument): the
    message that the orientation option takes N numbers, or None.

    Examples
    --------
    >>> one_too_many(["convert", "--quat", "1", "0", "0", "0", "-0.5"])
    "--quat takes 4 numbers (Q0 Q1 Q2 Q3); '-0.5' is one too many"
    >>> one_too_many(["convert", "--quat", "1", "0", "0", "0", "--to", "opk"]) is None
    True
    """
    args = list(args)
    for i, arg in enumerate(args):
        dest = arg[2:].replace("-", "_") if arg.startswith("--") else None
        record = _OPTION_FORMS.get(dest) or _OPTION_FAMILIES.get(dest)
        if record is None:
            continue
        n = record.width + (1 if dest in _OPTION_FAMILIES else 0)
        extra = args[i + 1 + n] if i + 1 + n < len(args) else None
        if extra is not None and _is_number(extra) and not os.path.exists(extra):
            return f"{_takes(record)}; {extra!r} is one too many"
    return None


def _takes(record) -> str:
    """"--quat takes 4 numbers (Q0 Q1 Q2 Q3)", "--euler takes SEQ and 3 numbers (…)"."""
    numbers = f"{record.width} number{'s' if record.width > 1 else ''}"
    selector = getattr(record, "selector", None) or getattr(record, "family", None) and "SEQ"
    lead = f"{selector} and " if selector else ""
    option = record.option or record.family
    return f"--{option} takes {lead}{numbers} ({record.metavar})"


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def modifiers_used(read=None, written=()) -> set[str]:
    """The modifiers consumed by reading form ``read`` and writing ``written``."""
    used: set[str] = set()
    if read is not None:
        used |= forms.get_form(read).reads
    for form in written:
        used |= forms.get_form(form).writes
    return used


def refuse_unused(used, candidates, doing: str, purposes: dict | None = None) -> None:
    """Exit 2 (UsageError) for an option among ``candidates`` that was given on the
    command line but is not in ``used``: an option that does nothing is refused.

    ``doing`` says what this run reads and writes ("'transform --quat' reads no
    angles"); ``purposes`` adds what the command's own candidates are for.
    """
    ctx = click.get_current_context(silent=True)
    if ctx is None:
        return
    purposes = {**forms.MODIFIERS, **(purposes or {})}
    for param in ctx.command.params:
        if param.name not in candidates or param.name in used:
            continue
        if ctx.get_parameter_source(param.name) in (ParameterSource.COMMANDLINE,
                                                    ParameterSource.ENVIRONMENT):
            flag = max(param.opts, key=len)
            raise click.UsageError(f"{flag} does nothing here: it is for "
                                   f"{purposes.get(param.name, 'another use')}, and {doing}")


def orientation_from_options(kwargs: dict, *, extra=None):
    """Resolve exactly one orientation option into a Similarity (rotation,
    translation, scale; ``similarity.rotation.planar`` for ``--angle``).

    Pops the orientation, repair and transform options from ``kwargs``.
    ``extra`` is ``(option, rotation)`` for a command's own orientation option
    (``matrix --enu``), counted like the shared ones.  Bad usage (none or
    several) raises click.UsageError (exit 2); bad values (a non-unit
    quaternion, a non-rotation matrix, a scale ≤ 0) raise DataError (exit 1),
    with the same text as the same value in a file row.
    """
    from rotcli.math.rotation import Rotation, Similarity

    given = [_flag(name) for name in given_orientations(kwargs)]
    if extra is not None and extra[1] is not None:
        given.append(extra[0])
    if len(given) > 1:
        raise click.UsageError("give only one of " + ", ".join(given))
    if not given:
        raise click.UsageError("give one orientation: " + ", ".join(
            _flag(n) for n in ORIENTATION_OPTIONS))
    check_stray_value(kwargs)
    flag, form, numbers = orientation_form(kwargs)
    options = form_options_from(kwargs)
    params_file = kwargs.get("params")
    for name in (*ORIENTATION_OPTIONS, "scalar_last", "normalize", "orthonormalize"):
        kwargs.pop(name, None)
    translation = kwargs.pop("translation", None)
    scale = kwargs.pop("scale", None)
    for option, given_value in (("--translation", translation), ("--scale", scale)):
        # click's float type accepts "nan" and "inf"
        if given_value is not None and not np.all(np.isfinite(given_value)):
            raise DataError("expected finite numbers, got "
                            + " ".join(repr(float(v)) for v in np.atleast_1d(given_value)),
                            source=option)
    if flag == "--params":
        from rotcli.io.params import read_params

        for option, given_value, what in (("--translation", translation, "translation"),
                                          ("--scale", scale, "scale")):
            if given_value is not None:
                raise click.UsageError(f"{option} cannot be combined with --params "
                                       f"(the parameter file carries the {what})")
        return read_params(params_file).similarity
    if form is None:
        rotation = extra[1]
    else:
        decoded = form.decode(numbers[None, :], options)
        if decoded.invalid[0]:
            raise DataError(decoded.problem(0).text(cli=True), source=flag)
        for mask, text, category in decoded.warnings:
            if mask[0]:
                import warnings

                warnings.warn(text, category, stacklevel=2)
        rotation = Rotation(decoded.matrices, single=True, planar=form.planar)
    try:
        return Similarity(rotation, np.zeros(3) if translation is None else translation,
                          1.0 if scale is None else scale)
    except DataError as err:   # the scale is the only value Similarity checks
        raise err.located(source="--scale") from None
