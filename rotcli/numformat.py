"""How rotcli writes one number: the single rule for every writer (stdlib only).

Conventions
-----------
- Lossless (``precision=None``): Python's ``repr``, the shortest text that
  reads back to the same float.  ``precision=N``: ``'%.Nf'``, the exact binary
  value rounded to N decimals, ties to even.
- No written number is ever a negative zero: ``-0.0`` is written ``0.0``, and
  a negative value that rounds to zero at N decimals (``-0.0001`` at 3) is
  written ``0.000``.  Point files (every engine path, the C kernel included),
  one-shot outputs and parameter files follow this rule.

This module imports nothing heavy, so one-shot commands can use it without
loading the point-file layer.

Examples
--------
>>> format_float(-0.0), format_float(-0.0001, 3), format_float(-0.0006, 3), format_float(0.1 + 0.2)
('0.0', '0.000', '-0.001', '0.30000000000000004')
"""

from __future__ import annotations

__all__ = ["format_float", "drop_negative_zero"]


def drop_negative_zero(text: str) -> str:
    """``text`` without its ``-`` when it is a zero (``-0.0``, ``-0.000``, ``-0``).

    Examples
    --------
    >>> drop_negative_zero("-0.000"), drop_negative_zero("-0.001"), drop_negative_zero("-inf")
    ('0.000', '-0.001', '-inf')
    """
    if text[:1] == "-" and not text.strip("-0.,"):
        return text[1:]
    return text


def format_float(value: float, precision: int | None = None) -> str:
    """One float as rotcli writes it (see the module conventions)."""
    value = float(value)
    text = repr(value) if precision is None else "%.*f" % (precision, value)
    return drop_negative_zero(text)
