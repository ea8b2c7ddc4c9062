"""Batch ``rotcli convert FILE --from A --to B`` between rotation forms.

Each chunk of rows goes through :func:`rotcli.math.forms.convert` -- the same
validator and converters as a single value on the command line -- with
whole-array numpy calls.  A row that is not a rotation (a zero or non-unit
quaternion, a non-rotation matrix, a zero axis, an angle too large) becomes
an invalid row of the engine (an error naming the line, or dropped with
``--skip-invalid``); renormalised quaternions and rows written at a gimbal
lock become warnings with their line numbers.
"""

from __future__ import annotations

from typing import Callable

import numpy as np

from rotcli.cli.orientation import form_options_from
from rotcli.math import forms

__all__ = ["LazyReasons", "row_result", "target_forms", "target_names", "pop_modifiers",
           "convert_file"]


class LazyReasons:
    """Per-row error texts, computed only for the rows that are reported."""

    def __init__(self, n: int, describe: Callable[[int], str]) -> None:
        self._n, self._describe = n, describe

    def __len__(self) -> int:
        return self._n

    def __getitem__(self, i: int) -> str:
        return self._describe(i)


def row_result(converted: forms.Converted):
    """The engine's RowResult of a :class:`~rotcli.math.forms.Converted` chunk,
    problems worded for the command line (``--normalize``)."""
    from rotcli.io import RowResult

    invalid = converted.invalid
    return RowResult(values=converted.values, invalid=invalid if invalid.any() else None,
                     invalid_reason=LazyReasons(len(invalid),
                                                lambda i: converted.problem(i).text(cli=True)),
                     warnings=[(mask, text) for mask, text, _ in converted.warnings])


def target_forms(to: str) -> tuple[str, ...]:
    """The forms written for ``--to`` (``all``: every form of ``--to all``)."""
    return forms.ALL_FORMS if to == "all" else (to,)


def target_names(to: str, scalar_last: bool) -> tuple[str, ...]:
    """Header names of the columns written for ``--to`` (SPEC §2)."""
    return tuple(n for t in target_forms(to) for n in forms.get_form(t).names(scalar_last))


def pop_modifiers(kwargs: dict) -> forms.FormOptions:
    """The modifiers of a batch run as FormOptions, popped from ``kwargs``."""
    options = form_options_from(kwargs)
    for name in ("units", "out_units", "scalar_last", "normalize", "orthonormalize"):
        kwargs.pop(name, None)
    return options


def convert_file(from_: str, to: str, *, keep: bool, kwargs: dict) -> None:
    """Run the batch conversion between rotation forms (see ``rotcli convert``)."""
    from rotcli.cli.pointfile import run_point_file
    from rotcli.io import ColumnEdit

    options = pop_modifiers(kwargs)
    source = forms.get_form(from_)
    targets = target_forms(to)

    def convert_rows(values: np.ndarray):
        return row_result(forms.convert(values, source, targets, options))

    edit = ColumnEdit(mode="keep" if keep else "replace",
                      new_names=target_names(to, options.scalar_last))
    # Without -c the header must name the orientation columns: the points'
    # fallback to the first numeric columns would read a camera file's X Y Z.
    run_point_file(kwargs, convert_rows, edit=edit,
                   default_columns=source.header_sets(options.scalar_last),
                   dims=(source.width,), numeric_fallback=False)
