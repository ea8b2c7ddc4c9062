"""The numpy path: a whole chunk split, parsed and rebuilt with array operations.

It takes the common chunk: it ends with a newline, every data line has the
needed fields, every coordinate field is plain number text (no spaces or
quotes around it), and any quote is where the CSV rules put one (quote parity
then masks the delimiters).  Any other chunk is declined (``parse`` returns
None) and goes to the reference path, which gives identical bytes.

Numbers are parsed with SWAR digit arithmetic (:func:`rotcli.io.numtext.parse_spans`,
exact, fields it cannot take through ``float()``), written by
:func:`rotcli.io.numtext.format_matrix`, lines rebuilt by the edit plan's
pieces (:mod:`rotcli.io.assemble`).
"""

from __future__ import annotations

import numpy as np

from rotcli.io.assemble import assemble_rows, gather
from rotcli.io.layout import Layout
from rotcli.io.numtext import PAD, format_matrix, parse_number, parse_spans, unaligned_words
from rotcli.io.plan import LINE_END, LINE_START, NEW, SRC
from rotcli.io.sink import ChunkRows

__all__ = ["NumpyPath", "NumpyRows", "outside_quotes"]


class NumpyRows(ChunkRows):
    """Rows of a chunk read by the numpy path.

    ``padded``/``body`` the chunk bytes (with and without '0' padding), ``nl``
    the offsets of every newline, ``dl`` the chunk-relative line index of each
    row, ``lsd`` each row's start, ``starts``/``ends`` raw field spans by field
    position (dicts of arrays), ``regular`` True when every line is a row.
    """

    path = "numpy"

    def __init__(self, layout: Layout, data: bytes, padded, body, nl, dl, lsd, starts, ends,
                 values, lines, regular):
        self.layout, self.data = layout, data
        self.padded, self.body, self.nl, self.dl, self.lsd = padded, body, nl, dl, lsd
        self.starts, self.ends = starts, ends
        self.values, self.lines, self.regular = values, lines, regular
        self.events = []

    def field_texts(self, j: int) -> list[bytes]:
        d = self.data
        return [d[a:b] for a, b in zip(self.starts[j].tolist(), self.ends[j].tolist())]

    def rewrite(self, new, keep=None):
        if len(self.dl) == 0:
            return self.data
        lay = self.layout
        opt = lay.options
        body, n, L = self.body, len(self.dl), len(self.data)
        all_kept = keep is None
        kept = None if all_kept else np.flatnonzero(keep)
        # the source of every piece: chunk bytes, one separator byte, the new texts
        srcs = [body, np.frombuffer(lay.sep, np.uint8)]
        sep_pos, base = L, L + 1
        offs, lens_new, mats = [], [], []
        for c in range(new.shape[1]):
            col = new[:, c] if all_kept else new[kept, c]
            mat, fln = format_matrix(col, opt.precision, opt.decimal_comma)
            mats.append((mat if len(col) else None, fln))
            w = mat.shape[1]
            fsrc = mat.reshape(-1)
            fst = np.arange(len(col)) * w + (w - fln)   # where each text starts in fsrc
            if not all_kept:
                full_s, full_l = np.zeros(n, np.int64), np.zeros(n, np.int64)
                full_s[kept], full_l[kept] = fst, fln
                fst, fln = full_s, full_l
            offs.append(fst + base)
            lens_new.append(fln)
            srcs.append(fsrc)
            base += len(fsrc)
        line_end = self.nl[self.dl] + 1
        kp = None if all_kept else keep.astype(np.int64)
        cols_s, cols_l, kinds = [], [], []
        if not self.regular or not all_kept:
            prev_end = np.empty_like(line_end)
            prev_end[0] = 0
            prev_end[1:] = line_end[:-1]
            cols_s.append(prev_end)   # gap: comments/blank lines before the row
            cols_l.append(self.lsd - prev_end)
            kinds.append("src")

        def at(cut_):
            if cut_ == LINE_START:
                return self.lsd
            if cut_ == LINE_END:
                return line_end
            # value edges are the raw ones here: coordinate fields hold only the number
            return (self.starts if (cut_ & 3) in (0, 2) else self.ends)[cut_ >> 2]

        for p in lay.plan.pieces(new.shape[1]):
            if p.kind == SRC:
                a, b = at(p.a), at(p.b)
                cols_s.append(a)
                cols_l.append(b - a if kp is None else (b - a) * kp)
                kinds.append("src")
            elif p.kind == NEW:
                cols_s.append(offs[p.a])
                cols_l.append(lens_new[p.a])
                kinds.append(p.a)
            else:
                cols_s.append(np.full(n, sep_pos))
                cols_l.append(np.ones(n, np.int64) if kp is None else kp)
                kinds.append("sep")
        out = None
        if all_kept:
            out = assemble_rows(self.padded, lay.sep, mats, kinds, cols_s, cols_l, L)
        if out is None:
            out = gather(np.concatenate(srcs), np.stack(cols_s, axis=1).ravel(),
                         np.stack(cols_l, axis=1).ravel())
        if L - int(line_end[-1]):   # comment/blank lines after the last row
            out = np.concatenate([out, body[int(line_end[-1]):]])
        return out


class NumpyPath:
    """Vectorised split and parse of a chunk; declines (None) what it cannot take."""

    name = "numpy"

    def __init__(self, layout: Layout):
        self.layout = layout

    def parse(self, data: bytes, first_line: int) -> NumpyRows | None:
        lay = self.layout
        quoted = b'"' in data
        if not data.endswith(b"\n") or (quoted and lay.delimiter is None):
            return None
        L = len(data)
        # '0' padding on both sides lets the number parser read whole 8-byte words
        padded = np.frombuffer(b"0" * PAD + data + b"0" * PAD, np.uint8)
        body = padded[PAD:PAD + L]
        need = lay.need
        is_delim = None
        if lay.delimiter is not None:
            is_delim = body == lay.delimiter[0]
            if quoted:
                outside = outside_quotes(body, lay.delimiter[0])
                if outside is None:
                    return None
                is_delim &= outside
            split = _split_regular(body, is_delim, need, lay.max_fields)
        else:
            split = None
        if split is not None:
            nl, dl, lsd, starts, ends = split
            regular = True
        else:
            regular = False
            got = _split_irregular(body, padded, is_delim, need, lay.delimiter is None,
                                   lay.max_fields)
            if got is None:
                return None
            nl, dl, lsd, starts, ends = got
        n = len(dl)
        if n == 0:
            return NumpyRows(lay, data, padded, body, nl, dl, lsd, starts, ends,
                             np.empty((0, lay.k)), np.empty(0, np.int64), regular)
        dc = lay.options.decimal_comma
        decsep = 44 if dc else 46
        seps = np.flatnonzero(body == decsep)
        words = unaligned_words(padded)
        values = np.empty((n, lay.k))
        for c, j in enumerate(lay.columns):
            v, ok = parse_spans(padded, starts[j], ends[j], seps, words, decsep)
            bad = np.flatnonzero(~ok)
            if len(bad):
                if len(bad) > max(64, n // 8):
                    return None
                for i, a, b in zip(bad.tolist(), starts[j][bad].tolist(), ends[j][bad].tolist()):
                    try:
                        v[i] = parse_number(data[a:b], dc)
                    except ValueError:
                        return None   # a real error: the reference path reports it
            values[:, c] = v
        return NumpyRows(lay, data, padded, body, nl, dl, lsd, starts, ends, values,
                         first_line + dl, regular)


def _split_irregular(body, padded, is_delim, need, whitespace, most=None):
    """Lines of any kind (comments, blank lines, varying field counts): ``(nl, dl, lsd,
    starts, ends)``, or None when a data line lacks a needed field, has more than
    ``most`` fields (the reference path reports it) or has leading spaces."""
    nl = np.flatnonzero(body == 10)
    ls = np.empty_like(nl)
    ls[0] = 0
    ls[1:] = nl[:-1] + 1
    cr = padded[nl - 1 + PAD] == 13   # nl[0]-1 may be -1: a '0' pad byte, never '\r'
    le = nl - cr
    comment = body[ls] == 35
    if whitespace:
        sep = (body == 32) | (body == 9) | (body == 10)
        sep[nl[cr] - 1] = True
        edges = np.flatnonzero(sep[1:] != sep[:-1]) + 1
        if not sep[0]:
            edges = np.concatenate(([0], edges))
        fs, fe = edges[0::2], edges[1::2]
        c0 = np.searchsorted(fs, ls)
        nf = np.searchsorted(fs, le) - c0
        dl = np.flatnonzero(~comment & (nf > 0))
        c0 = c0[dl]
        if len(dl) and (int(nf[dl].min()) <= need
                        or most is not None and int(nf[dl].max()) > most):
            return None
        starts = {j: fs[c0 + j] for j in range(need + 1)}
        ends = {j: fe[c0 + j] for j in range(need + 1)}
    else:
        first = body[ls]
        if np.any(((first == 32) | (first == 9)) & ~comment):
            return None   # leading spaces: let the reference path strip them
        dpos = np.flatnonzero(is_delim)
        dl = np.flatnonzero(~comment & (le > ls))
        lsd, led = ls[dl], le[dl]
        c0 = np.searchsorted(dpos, lsd)
        nd = np.searchsorted(dpos, led) - c0
        if len(dl) and (int(nd.min()) < need or most is not None and int(nd.max()) >= most):
            return None
        top = max(len(dpos) - 1, 0)
        starts = {j: (lsd if j == 0 else dpos[c0 + (j - 1)] + 1) for j in range(need + 1)}
        ends = {j: (led if len(dpos) == 0 else
                    np.where(nd > j, dpos[np.minimum(c0 + j, top)], led))
                for j in range(need + 1)}
    return nl, dl, ls[dl], starts, ends


def _split_regular(body: np.ndarray, is_delim: np.ndarray, need: int, most=None):
    """Delimited chunk where every line is a data line with the same field count.

    The delimiters (``is_delim``: not inside quotes) and newlines then form
    an ``(n, F)`` grid; no search needed.  Returns None if the chunk is not
    like that.
    """
    first_nl = int(np.argmax(body == 10))
    nfields = int(np.count_nonzero(is_delim[:first_nl])) + 1
    if nfields <= need or (most is not None and nfields > most):
        return None
    pos = np.flatnonzero(is_delim | (body == 10))
    if len(pos) % nfields:
        return None
    grid = pos.reshape(-1, nfields)
    nl = grid[:, -1]
    if not (body[nl] == 10).all() or np.count_nonzero(body == 10) != len(nl):
        return None
    lsd = np.empty_like(nl)
    lsd[0] = 0
    lsd[1:] = nl[:-1] + 1
    first = body[lsd]
    # comment, blank, leading-space lines go the general way
    if ((first == 35) | (first == 32) | (first == 9) | (first == 10) | (first == 13)).any():
        return None
    le = nl - (body[nl - 1] == 13)
    starts, ends = {}, {}
    for j in range(need + 1):
        starts[j] = lsd if j == 0 else grid[:, j - 1] + 1
        ends[j] = grid[:, j] if j < nfields - 1 else le
    return nl, np.arange(len(nl)), lsd, starts, ends


def outside_quotes(body: np.ndarray, delim: int) -> np.ndarray | None:
    """Mask of the bytes outside CSV quotes, or None when a quote is not where the
    CSV rules of :mod:`rotcli.io.lines` put one (then the reference path decides).

    A quoted field opens with ``"`` at the start of a line or after a delimiter
    and closes with ``"`` before a delimiter or the line end; ``""`` inside is
    a literal quote (it closes and reopens, so the parity trick still holds).
    A newline inside quotes is for the reference path too.
    """
    quote = body == 34
    parity = np.cumsum(quote, dtype=np.int64) & 1   # after each byte: inside quotes?
    at = np.flatnonzero(quote)
    opens = at[parity[at] == 1]
    closes = at[parity[at] == 0]
    before = np.where(opens > 0, body[np.maximum(opens - 1, 0)], 10)
    # an opening quote follows a line start, a delimiter, or (doubled "") a closing quote
    if not np.all((before == 10) | (before == delim) | (before == 34)):
        return None
    after = body[np.minimum(closes + 1, len(body) - 1)]
    if not np.all((after == delim) | (after == 10) | (after == 13) | (after == 34)):
        return None
    newline = body == 10
    if np.any(newline & (parity == 1)):
        return None
    # a byte is inside when the quotes before it are odd; quote bytes themselves
    # are never delimiters, so the inclusive count is fine for every other byte
    return parity == 0
