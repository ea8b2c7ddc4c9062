"""What every pose format shares: the format record, options, numbers, bad rows.

Conventions
-----------
- A format is one :class:`PoseFormat` record ``{name, detect, read, write}``
  in the registry of :mod:`rotcli.io.poses`; nothing outside a format's
  module knows its layout.
- ``read(data, source, options)`` gets the whole file as bytes and returns
  :class:`rotcli.math.pose.Poses`; ``write(poses, options)`` returns the
  bytes of the file (the caller writes them atomically).
- Numbers written: the shortest text that reads back to the same float
  (``repr``), or ``--precision N`` decimals (``'%.Nf'``), through
  :func:`rotcli.io.numtext.format_numbers`; a negative zero is never
  written (``-0.0`` → ``0.0``, ``-0.000`` → ``0.000``).
- Bad input is a :class:`~rotcli.errors.DataError` naming ``file:line``;
  with ``skip_invalid`` the camera is dropped instead and reported as
  ``skipped: file:line: message`` (the CLI prints the count).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from rotcli.errors import DataError
from rotcli.io.numtext import format_numbers
from rotcli.record import field, record

__all__ = ["PoseFormat", "PoseOptions", "numbers", "number_columns", "parse_float",
           "drop_invalid", "decode_rotations", "text_lines"]


@record(frozen=True)
class PoseOptions:
    """How pose files are read and written.

    ``pose``, ``camera_axes``, ``position``, ``rotation_form``, ``read_form``,
    ``units`` and ``delimiter`` describe a CSV of poses (``csv`` format) only.
    ``output_name`` lets a writer choose a variant from the file name
    (COLMAP: ``images.bin`` is the binary model).
    """

    precision: int | None = None
    skip_invalid: bool = False
    normalize: bool = False
    orthonormalize: bool = False
    report: Callable[[str], None] = field(default=lambda message: None, compare=False)
    output_name: str | None = None
    cli_names: bool = False               # problems name --normalize (CLI), not normalize=True
    pose: str = "c2w"
    camera_axes: str = "photo"
    position: str = "center"
    rotation_form: str | None = None      # the form written (csv: default opk)
    read_form: str | None = None          # the form read (csv: default told from the header)
    read_as: tuple | None = None          # (pose, camera_axes, position) of a CSV read, if not these
    units: str | None = None              # None: the form's own unit (deg; rad for rotvec)
    delimiter: str | None = None


@record(frozen=True)
class PoseFormat:
    """One pose-file format of the registry.

    ``detect(name, head)`` says from the file name and its first bytes whether
    a file is in this format (a cheap, conservative test).
    """

    name: str
    summary: str
    detect: Callable[[str, bytes], bool]
    read: Callable[[bytes, str, PoseOptions], object]
    write: Callable[[object, PoseOptions], bytes]


def numbers(values, precision: int | None = None) -> list[str]:
    """Text of floats as pose writers write them: lossless or N decimals, no ``-0``.

    Examples
    --------
    >>> numbers([-0.0, 0.1 + 0.2, -1e-9], 3)
    ['0.000', '0.300', '0.000']
    >>> numbers([-0.0, 2.5])
    ['0.0', '2.5']
    """
    arr = np.asarray(values, dtype=np.float64).reshape(-1) + 0.0   # −0.0 + 0.0 is +0.0
    if precision is None:
        return list(map(repr, arr.tolist()))   # what format_numbers writes, without its matrix
    # format_numbers writes no negative zero (the one rule, rotcli.numformat)
    return format_numbers(arr, precision)


def number_columns(array, precision: int | None = None) -> list[list[str]]:
    """The columns of an (N, k) array as lists of text (see :func:`numbers`)."""
    arr = np.asarray(array, dtype=np.float64)
    if arr.ndim == 1:
        arr = arr[:, None]
    flat = numbers(arr.T.reshape(-1), precision)
    n = arr.shape[0]
    return [flat[j * n:(j + 1) * n] for j in range(arr.shape[1])]


def parse_float(text: str, *, source: str, line: int | None, what: str) -> float:
    """One number read from a pose file; a DataError naming the place if it is not one.

    Examples
    --------
    >>> parse_float("1.5", source="f", line=3, what="QW")
    1.5
    """
    from rotcli.io.numtext import parse_number

    try:
        return parse_number(text.strip())
    except ValueError:
        raise DataError(f"{what}: cannot parse {text!r} as a number", source=source,
                        line=line) from None


def text_lines(data: bytes, source: str) -> list[str]:
    """The lines of a text pose file (UTF-8, BOM and CR removed)."""
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as err:
        line = data[:err.start].count(b"\n") + 1
        raise DataError("not UTF-8 text", source=source, line=line) from None
    return [ln.rstrip("\r") for ln in text.split("\n")]


def drop_invalid(bad: np.ndarray, messages: Callable[[int], str], lines, source: str,
                 options: PoseOptions) -> np.ndarray:
    """Raise for the first bad camera (``file:line: message``), or with
    ``skip_invalid`` report each and return the mask of cameras to keep."""
    bad = np.asarray(bad, dtype=bool)
    if not bad.any():
        return ~bad
    idx = np.flatnonzero(bad)
    line_of = (lambda i: None) if lines is None else (lambda i: int(lines[i]))
    if not options.skip_invalid:
        i = int(idx[0])
        raise DataError(messages(i), source=source, line=line_of(i))
    for i in idx.tolist():
        where = source if line_of(i) is None else f"{source}:{line_of(i)}"
        options.report(f"skipped: {where}: {messages(i)}")
    return ~bad


def decode_rotations(form: str, values, source: str, lines, options: PoseOptions,
                     what: str = "") -> tuple[np.ndarray, np.ndarray]:
    """Rotations read in, through the one validator of the rotation-form registry.

    ``values`` (N, width) of ``form`` (``quat``: q0 first; ``matrix``: row-major)
    → ``(matrices (N, 3, 3), keep mask)``: a bad row raises (``file:line``) or,
    with ``skip_invalid``, is reported and dropped; renormalised quaternions are
    warned about once per file.  ``what`` prefixes the messages.
    """
    from rotcli.math.forms import FormOptions, get_form

    decoded = get_form(form).decode(np.asarray(values, dtype=np.float64),
                                    FormOptions(normalize=options.normalize,
                                                orthonormalize=options.orthonormalize))
    keep = drop_invalid(decoded.invalid,
                        lambda i: what + decoded.problem(i).text(cli=options.cli_names),
                        lines, source, options)
    for mask, text, _category in decoded.warnings:
        n = int(np.count_nonzero(mask & keep))
        if n:
            options.report(f"warning: {source}: {what}{text} ({n} camera{'s' if n > 1 else ''})")
    return decoded.matrices, keep
