"""Datum transformations on the command line: ``--helmert`` and ``--proj``.

Two more ways to give the transformation of ``transform``, ``matrix`` and
``convert``, beside the rotation forms of :mod:`rotcli.cli.orientation`
(exactly one of all of them).  Each is one record of :data:`DATUM_SOURCES`
(option, what it builds); the modifiers belong to ``--helmert``:

- ``--helmert TX TY TZ RX RY RZ S``: metres, rotations in ``--units``
  (default arc seconds here), S in ppm, with the required
  ``--convention position-vector|coordinate-frame``; ``--small-angle``
  (PROJ's linearised matrix; exact by default), ``--pivot X Y Z``
  (Molodensky–Badekas), ``--rates DTX DTY DTZ DRX DRY DRZ DS`` (per year,
  same units) with ``--reference-epoch T0``;
- ``--proj "+proj=helmert …"`` (or molobadekas, affine; a pipeline of one
  step): read strictly by :func:`rotcli.io.projstring.parse_proj`.
- A time-dependent transformation needs the epoch: ``--epoch T`` (every
  point), or for ``transform`` ``--epoch-column NAME`` (one per point; a
  missing or unparseable epoch is an error naming its line).

Conventions: :mod:`rotcli.math.helmert` (one place).
"""

from __future__ import annotations

import sys

import click

from rotcli.cli.orientation import given_orientations, orientation_from_options
from rotcli.errors import DataError
from rotcli.record import record

__all__ = ["DATUM_SOURCES", "DATUM_MODIFIERS", "Resolved", "datum_options", "datum_given",
           "resolve_transformation", "as_similarity", "linear_matrix", "proj_text",
           "refuse_datum_modifiers"]

_CONVENTIONS = click.Choice(["position-vector", "coordinate-frame"], case_sensitive=False)

#: Modifiers of ``--helmert`` (click destinations) and what they are for.
DATUM_MODIFIERS = {"convention": "--helmert", "small_angle": "--helmert", "pivot": "--helmert",
                   "rates": "--helmert", "reference_epoch": "--rates",
                   "epoch": "a time-dependent transformation (--rates, or +t_epoch in --proj)"}


def _helmert(kwargs: dict, value):
    from rotcli.math.helmert import Helmert, HelmertRates
    from rotcli.math.units import to_radians

    units = kwargs.get("units") or "arcsec"
    if kwargs.get("convention") is None:
        raise click.UsageError("--helmert needs --convention position-vector or "
                               "--convention coordinate-frame (the sign of the rotations)")
    rates = kwargs.get("rates")
    t0 = kwargs.get("reference_epoch")
    if (rates is None) != (t0 is None):
        raise click.UsageError("--rates and --reference-epoch go together")
    rate_obj = None
    if rates is not None:
        rate_obj = HelmertRates(rates[:3], to_radians(rates[3:6], units), rates[6])
    try:
        return Helmert(value[:3], to_radians(value[3:6], units), value[6], kwargs["convention"],
                       small_angle=bool(kwargs.get("small_angle")), pivot=kwargs.get("pivot"),
                       rates=rate_obj, reference_epoch=t0)
    except DataError as err:
        raise err.located(source="--helmert") from None


def _proj(kwargs: dict, value):
    from rotcli.io.projstring import parse_proj

    used = [f"--{n.replace('_', '-')}" for n in
            ("convention", "small_angle", "pivot", "rates", "reference_epoch")
            if kwargs.get(n) not in (None, False)]
    if used:
        raise click.UsageError(f"{used[0]} does nothing with --proj: the PROJ string carries "
                               "the whole transformation")
    return parse_proj(value, source="--proj")


#: The datum sources: click destination → builder(kwargs, value).
DATUM_SOURCES = {"helmert": _helmert, "proj": _proj}


def datum_options(func):
    """``--helmert`` with its modifiers, ``--proj`` and ``--epoch``."""
    for decorator in reversed([
        click.option("--helmert", nargs=7, type=float, default=None,
                     metavar="TX TY TZ RX RY RZ S",
                     help="Helmert datum transformation: T in m, rotations in --units "
                          "(default arcsec here), S in ppm; needs --convention."),
        click.option("--convention", type=_CONVENTIONS, default=None,
                     help="Rotation convention of --helmert: position-vector (EPSG 9606, "
                          "PROJ position_vector) or coordinate-frame (EPSG 9607)."),
        click.option("--small-angle", is_flag=True,
                     help="--helmert with PROJ's linearised rotation matrix (PROJ without "
                          "+exact) instead of the exact one."),
        click.option("--pivot", nargs=3, type=float, default=None, metavar="X Y Z",
                     help="Molodensky–Badekas evaluation point of --helmert."),
        click.option("--rates", nargs=7, type=float, default=None,
                     metavar="DTX DTY DTZ DRX DRY DRZ DS",
                     help="Per-year rates of the --helmert parameters (same units); needs "
                          "--reference-epoch."),
        click.option("--reference-epoch", type=float, default=None, metavar="T0",
                     help="Reference epoch of --rates (decimal year)."),
        click.option("--epoch", type=float, default=None, metavar="T",
                     help="Observation epoch (decimal year) for a time-dependent transformation."),
        click.option("--proj", "proj", default=None, metavar="'+proj=helmert …'",
                     help="A PROJ helmert, molobadekas or affine step (read strictly)."),
    ]):
        func = decorator(func)
    return func


def datum_given(kwargs: dict) -> str | None:
    """The datum option given (``--helmert``/``--proj``), or None."""
    given = [name for name in DATUM_SOURCES if kwargs.get(name) is not None]
    return f"--{given[0]}" if given else None


@record(frozen=True)
class Resolved:
    """The transformation of one run: ``operation`` (Similarity, Helmert or Affine),
    whether it is applied inverted (a ``+inv`` step), and the fixed epoch."""

    operation: object
    inverse: bool = False
    epoch: float | None = None

    @property
    def similarity(self):
        """The operation as a Similarity when it is one (else None)."""
        from rotcli.math.rotation import Similarity

        return self.operation if isinstance(self.operation, Similarity) else None


def resolve_transformation(kwargs: dict, *, extra=None, epoch_column=None) -> Resolved:
    """One resolver for every transformation option: rotation forms (and --params)
    through :func:`orientation_from_options`, ``--helmert``/``--proj`` here.

    Pops what it reads.  Usage errors exit 2, bad values 1.
    """
    names = [n for n in DATUM_SOURCES if kwargs.get(n) is not None]
    values = {n: kwargs.pop(n, None) for n in DATUM_SOURCES}
    mods = {n: kwargs.pop(n, None) for n in DATUM_MODIFIERS}
    epoch = mods.pop("epoch")
    translation = kwargs.get("translation")
    if translation is not None and len(translation) == 2:
        if kwargs.get("angle") is None:
            raise click.UsageError("--translation TX TY (two numbers) is for 2-D points with "
                                   "--angle; give TX TY TZ for a 3-D transformation")
        kwargs["translation"] = (*translation, 0.0)
    if not names:
        stray = [n for n, v in mods.items() if v not in (None, False)]
        if stray or epoch is not None or epoch_column is not None:
            name = (stray or ["epoch" if epoch is not None else "epoch_column"])[0]
            raise click.UsageError(f"--{name.replace('_', '-')} does nothing here: it is for "
                                   f"{DATUM_MODIFIERS.get(name, 'a time-dependent transformation')}")
        return Resolved(orientation_from_options(kwargs, extra=extra))
    others = [f"--{n.replace('_', '-')}" for n in given_orientations(kwargs)]
    if extra is not None and extra[1] is not None:
        others.append(extra[0])
    if len(names) > 1 or others:
        raise click.UsageError("give only one of " + ", ".join(
            [f"--{n}" for n in names] + others))
    for option in ("translation", "scale"):
        if kwargs.pop(option, None) is not None:
            raise click.UsageError(f"--{option} cannot be combined with --{names[0]} "
                                   f"(it carries the {option})")
    from rotcli.cli.orientation import ORIENTATION_OPTIONS

    for name in (*ORIENTATION_OPTIONS, "scalar_last", "normalize", "orthonormalize"):
        kwargs.pop(name, None)
    built = DATUM_SOURCES[names[0]]({**kwargs, **mods}, values[names[0]])
    inverse = False
    if names[0] == "proj":
        built, inverse = built.operation, built.inverse
    dependent = getattr(built, "time_dependent", False)
    if dependent and epoch is not None and epoch_column is not None:
        raise click.UsageError("give --epoch or --epoch-column, not both")
    if not dependent and (epoch is not None or epoch_column is not None):
        raise click.UsageError(f"{'--epoch' if epoch is not None else '--epoch-column'} does "
                               "nothing here: the transformation has no rates")
    return Resolved(built, inverse, epoch)


def _need_epoch(op, epoch) -> None:
    if getattr(op, "time_dependent", False) and epoch is None:
        raise click.UsageError("a time-dependent transformation needs the epoch here: --epoch T")


def as_similarity(resolved: Resolved):
    """The transformation as a Similarity ``X = T + s·R·x`` (for the rotation forms and
    the parameter file); DataError when it is not one (the small-angle matrix, a
    general affine map)."""
    from rotcli.math.rotation import Rotation, Similarity

    op = resolved.operation
    affine = sys.modules.get("rotcli.math.affine")   # an Affine exists only if its module does
    if isinstance(op, Similarity):
        sim = op
    elif affine is not None and isinstance(op, affine.Affine):
        parts = op.as_similarity_parts()
        if parts is None:
            raise DataError("the affine map is not a similarity (its matrix is not a scaled "
                            "rotation): only --format proj or the matrix itself can show it",
                            source="--proj")
        sim = Similarity(Rotation.from_matrix(parts[0]), parts[1], parts[2])
    else:
        if op.small_angle:
            raise DataError("the small-angle (linearised) Helmert matrix is not a rotation: "
                            "leave out --small-angle (or +exact in --proj) for its rotation, "
                            "or use --format proj")
        _need_epoch(op, resolved.epoch)
        m, t, k = op.similarity_parts(resolved.epoch)
        sim = Similarity(Rotation.from_matrix(m), t, k)
    if resolved.inverse:
        rot = sim.rotation.inv()
        sim = Similarity(rot, -rot.apply(sim.translation) / sim.scale, 1.0 / sim.scale)
    return sim


def linear_matrix(resolved: Resolved):
    """The 3×3 (2×2 for a plane rotation) matrix applied to the points: R, the Helmert
    M (linearised with --small-angle) or the affine A."""
    import numpy as np

    from rotcli.math.affine import Affine
    from rotcli.math.rotation import Similarity

    op = resolved.operation
    if isinstance(op, Similarity):
        rot = op.rotation.inv() if resolved.inverse else op.rotation
        return rot.as_plane_matrix() if rot.planar else rot.as_matrix()
    if isinstance(op, Affine):
        return np.linalg.inv(op.matrix) if resolved.inverse else op.matrix
    _need_epoch(op, resolved.epoch)
    m = op.matrix(resolved.epoch)
    return m.T if resolved.inverse else m


def proj_text(resolved: Resolved) -> str:
    """The PROJ step (a pipeline with ``+inv`` for an inverted one)."""
    from rotcli.io.projstring import to_proj

    text = to_proj(resolved.operation, epoch=resolved.epoch)
    return f"+proj=pipeline +step +inv {text}" if resolved.inverse else text


def refuse_datum_modifiers(kwargs: dict) -> None:
    """Pop the datum options of a run that takes none (``convert FILE``): a given one
    does nothing, so it is refused (exit 2)."""
    for name in (*DATUM_SOURCES, *DATUM_MODIFIERS):
        value = kwargs.pop(name, None)
        if value not in (None, False):
            raise click.UsageError(f"--{name.replace('_', '-')} does nothing here: it is for "
                                   f"{DATUM_MODIFIERS.get(name, 'one transformation')}, not a "
                                   "file of rotations")
