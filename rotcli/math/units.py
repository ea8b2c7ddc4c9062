"""Angle units: the one place that knows how many degrees, radians, gon, arc
seconds or milligon make a turn (one conversion table, :data:`HALF_TURN`).

Conventions
-----------
- ``deg``: 360 per full turn (the default everywhere in rotcli).
- ``rad``: 2π per full turn.
- ``gon``: 400 per full turn (grad; common in European surveying).
- ``arcsec``: 1 296 000 per full turn (3600 per degree; datum rotations,
  PROJ's ``+rx``/``+ry``/``+rz``/``+theta``).
- ``mgon``: 400 000 per full turn (1/1000 gon; datum rotations in gon countries).

Internally every angle is in radians; units are applied only where angles
enter (parsing) or leave (writing).

Glossary
--------
unit
    An :class:`AngleUnit` or its text value ``"deg" | "rad" | "gon"``.
half_turn
    The value of π radians in a unit: 180, π, 200, 648 000 or 200 000.
"""

from __future__ import annotations

import enum
import math

import numpy as np

__all__ = ["AngleUnit", "HALF_TURN", "to_radians", "from_radians", "wrap_half_open"]


class AngleUnit(str, enum.Enum):
    """Angle units accepted by ``--units`` / ``--out-units``.

    Examples
    --------
    >>> AngleUnit("gon").half_turn
    200.0
    >>> AngleUnit("arcsec").half_turn
    648000.0
    """

    DEG = "deg"
    RAD = "rad"
    GON = "gon"
    ARCSEC = "arcsec"
    MGON = "mgon"

    @property
    def half_turn(self) -> float:
        """The value of π radians in this unit."""
        return HALF_TURN[self]

    def __str__(self) -> str:  # so that f"{unit}" prints "deg", not "AngleUnit.DEG"
        return self.value


#: The value of π radians in each unit: the one conversion table.
HALF_TURN = {AngleUnit.DEG: 180.0, AngleUnit.RAD: math.pi, AngleUnit.GON: 200.0,
             AngleUnit.ARCSEC: 648000.0, AngleUnit.MGON: 200000.0}


def _unit(unit: AngleUnit | str) -> AngleUnit:
    try:
        return AngleUnit(unit)
    except ValueError:
        raise ValueError(f"unknown angle unit {unit!r}: expected one of "
                         + ", ".join(u.value for u in AngleUnit)) from None


def to_radians(values, unit: AngleUnit | str = AngleUnit.DEG) -> np.ndarray:
    """Convert angles from ``unit`` to radians.

    Examples
    --------
    >>> float(to_radians(100.0, "gon")) == math.pi / 2
    True
    >>> float(to_radians(3600.0, "arcsec")) == float(to_radians(1.0, "deg"))
    True
    """
    unit = _unit(unit)
    values = np.asarray(values, dtype=np.float64)
    if unit is AngleUnit.RAD:
        return values
    # Multiply by π first and divide by the half turn: 90° and 100 gon give π/2 exactly.
    return values * math.pi / unit.half_turn


def from_radians(values, unit: AngleUnit | str = AngleUnit.DEG) -> np.ndarray:
    """Convert angles from radians to ``unit``.

    Examples
    --------
    >>> float(from_radians(math.pi / 2, "deg"))
    90.0
    >>> float(from_radians(math.pi / 2, "mgon"))
    100000.0
    """
    unit = _unit(unit)
    values = np.asarray(values, dtype=np.float64)
    if unit is AngleUnit.RAD:
        return values
    return values * unit.half_turn / math.pi


def wrap_half_open(radians) -> np.ndarray:
    """Map angles (radians) into (−π, π]; −π becomes +π.

    Examples
    --------
    >>> float(wrap_half_open(-math.pi)) == math.pi
    True
    """
    radians = np.asarray(radians, dtype=np.float64)
    # Leave in-range values bit-for-bit alone; only wrap what is outside.
    inside = (radians > -math.pi) & (radians <= math.pi)
    wrapped = np.remainder(radians + math.pi, 2 * math.pi) - math.pi  # [−π, π)
    wrapped = np.where(wrapped <= -math.pi, wrapped + 2 * math.pi, wrapped)
    return np.where(inside, radians, wrapped)
