/*
 * The kernel's two-step path: parse() splits a chunk's lines and parses the
 * coordinate fields into doubles; the sink maps them (numpy); assemble()
 * formats the new values and rebuilds the chunk by the edit plan's pieces.
 * Both release the GIL for their main loop.
 *
 * Declining: parse returns -1 when the chunk is not one it takes (a quote, a
 * line without the needed fields, text that is not a number, a number out of
 * range, no final newline).  The caller then hands the chunk to the numpy or
 * reference path, which produce the same bytes and the error messages.
 */

#include "fields.h"
#include "kernel.h"

/* ------------------------------------------------------------------ parse() */

typedef struct { Py_ssize_t row, col, a, b; } Later;

/* parse(data, delim, decimal_comma, columns, need, max_fields, cuts, values, lines, bounds)
 *   -> n or -1 (max_fields: most fields a data line may have, -1 for no limit)
 *
 * delim: byte value, or -1 for runs of spaces/tabs.  columns: the k coordinate
 * field positions.  cuts: field cuts 4*j + edge (edge 0/1 raw start/end, 2/3
 * value start/end) wanted per row.  values (float64, nmax*k), lines (int64,
 * nmax: 0-based line index in the chunk), bounds (int64, nmax*(2+len(cuts)):
 * row start, row end after its terminator, then the cuts) are filled for the
 * n data rows. */
PyObject *k_parse(PyObject *self, PyObject *args) {
    Py_buffer data, colb, cutb, valb, lineb, boundb;
    int delim, dc, need, max_fields;
    if (!PyArg_ParseTuple(args, "y*iiy*iiy*w*w*w*", &data, &delim, &dc, &colb, &need,
                          &max_fields, &cutb, &valb, &lineb, &boundb))
        return NULL;
    const char *buf = data.buf;
    Py_ssize_t L = data.len;
    const int32_t *cols = colb.buf;
    int k = (int)(colb.len / 4);
    const int32_t *cuts = cutb.buf;
    int ncut = (int)(cutb.len / 4);
    int width = 2 + ncut;
    double *values = valb.buf;
    int64_t *lines = lineb.buf;
    int64_t *bounds = boundb.buf;
    Py_ssize_t nmax = lineb.len / 8;
    char dsep = dc ? ',' : '.';
    Py_ssize_t n = 0, nlater = 0, cap_later = 0;
    Later *later = NULL;
    int declined = 0;
    int64_t *f = malloc(sizeof(int64_t) * 4 * (size_t)(need + 1));
    Fields fl = {buf, delim, need, max_fields, dsep, f, NULL, NULL, NULL};
    if (!f) { declined = 2; goto done; }

    Py_BEGIN_ALLOW_THREADS
    if (L == 0 || buf[L - 1] != '\n' || memchr(buf, '"', (size_t)L) != NULL) declined = 1;
    Py_ssize_t ls = 0, lineno = 0;
    while (!declined && ls < L) {
        const char *nlp = memchr(buf + ls, '\n', (size_t)(L - ls));
        Py_ssize_t nl = nlp - buf;
        Py_ssize_t le = (nl > ls && buf[nl - 1] == '\r') ? nl - 1 : nl;   /* content end */
        Py_ssize_t i = ls;
        while (i < le && (buf[i] == ' ' || buf[i] == '\t')) i++;
        if ((le > ls && buf[ls] == '#') || i == le) {   /* comment or blank: passthrough */
            ls = nl + 1;
            lineno++;
            continue;
        }
        /* fields 0..need: raw and value spans (a field missing, or more fields
         * than the header: declined, the reference path says so) */
        if (!split_fields(&fl, ls, le) || n >= nmax) { declined = 1; break; }
        for (int c = 0; c < k; c++) {
            int64_t a = f[4 * cols[c] + 2], b = f[4 * cols[c] + 3];
            int r = parse_number(buf + a, buf + b, dsep, &values[n * k + c]);
            if (r == NUM_BAD) { declined = 1; break; }
            if (r == NUM_LATER) {
                if (nlater == cap_later) {
                    cap_later = cap_later ? 2 * cap_later : 64;
                    Later *nw = realloc(later, sizeof(Later) * (size_t)cap_later);
                    if (!nw) { declined = 2; break; }
                    later = nw;
                }
                later[nlater++] = (Later){n, c, a, b};
            }
        }
        if (declined) break;
        int64_t *bd = bounds + n * width;
        bd[0] = ls;
        bd[1] = nl + 1;
        for (int c = 0; c < ncut; c++) bd[2 + c] = f[cuts[c]];
        lines[n] = lineno;
        n++;
        ls = nl + 1;
        lineno++;
    }
    Py_END_ALLOW_THREADS

    /* the fields only float() can give, with the GIL */
    for (Py_ssize_t i = 0; !declined && i < nlater; i++) {
        Later *t = &later[i];
        Py_ssize_t len = t->b - t->a;
        char tmp[512];
        if (len >= (Py_ssize_t)sizeof(tmp)) { declined = 1; break; }
        memcpy(tmp, buf + t->a, (size_t)len);
        tmp[len] = 0;
        if (dc) for (Py_ssize_t q = 0; q < len; q++) if (tmp[q] == ',') tmp[q] = '.';
        char *endp;
        double v = PyOS_string_to_double(tmp, &endp, NULL);
        if (v == -1.0 && PyErr_Occurred()) { PyErr_Clear(); declined = 1; break; }
        if (endp != tmp + len) { declined = 1; break; }
        if (isinf(v)) {   /* 1e400 overflows: an error unless written as inf */
            int named = 0;
            for (Py_ssize_t q = 0; q < len; q++) if ((tmp[q] | 32) == 'i') named = 1;
            if (!named) { declined = 1; break; }
        }
        values[t->row * k + t->col] = v;
    }
done:
    free(f);
    free(later);
    PyBuffer_Release(&data); PyBuffer_Release(&colb); PyBuffer_Release(&cutb);
    PyBuffer_Release(&valb); PyBuffer_Release(&lineb); PyBuffer_Release(&boundb);
    if (declined == 2) return PyErr_NoMemory();
    return PyLong_FromSsize_t(declined ? -1 : n);
}

/* ------------------------------------------------------------------ assemble() */

/* assemble(data, bounds, width, new, m, keep, pieces, precision, decimal_comma, sep) -> bytes
 *
 * bounds as filled by parse (n rows of `width` int64: row start, row end, cuts);
 * new: float64 n*m; keep: uint8 n (or empty: all kept); pieces: int32 triples
 * (kind, a, b): kind 0 copies the row's bytes from bound a to bound b, kind 1
 * writes new value a, kind 2 writes sep.  Lines between rows pass through. */
PyObject *k_assemble(PyObject *self, PyObject *args) {
    Py_buffer data, boundb, newb, keepb, pieceb;
    int width, m, precision, dc, sep;
    if (!PyArg_ParseTuple(args, "y*y*iy*iy*y*iii", &data, &boundb, &width, &newb, &m, &keepb,
                          &pieceb, &precision, &dc, &sep))
        return NULL;
    const char *buf = data.buf;
    const int64_t *bounds = boundb.buf;
    Py_ssize_t n = boundb.len / 8 / width;
    const double *nv = newb.buf;
    const uint8_t *keep = keepb.len ? keepb.buf : NULL;
    const int32_t *pc = pieceb.buf;
    int npc = (int)(pieceb.len / 12);
    PyObject *result = NULL, *texts_py = NULL;
    Py_ssize_t nval = n * m;
    char *slots = malloc((size_t)(nval ? nval : 1) * SLOT);
    uint8_t *tlen = malloc((size_t)(nval ? nval : 1));
    const char **tptr = malloc(sizeof(char *) * (size_t)(nval ? nval : 1));
    if (!slots || !tlen || !tptr) { PyErr_NoMemory(); goto out; }
    Py_ssize_t nslow = 0;

    Py_BEGIN_ALLOW_THREADS
    for (Py_ssize_t i = 0; i < nval; i++) {
        if (keep && !keep[i / m]) { tlen[i] = 0; tptr[i] = slots; continue; }
        int len = format_value(nv[i], precision, slots + i * SLOT);
        if (len == 0) nslow++;
        else if (dc) for (int q = 0; q < len; q++) if (slots[i * SLOT + q] == '.') slots[i * SLOT + q] = ',';
        tlen[i] = (uint8_t)len;
        tptr[i] = slots + i * SLOT;
    }
    Py_END_ALLOW_THREADS

    /* values outside the kernel's ranges: Python's own repr / '%.Nf' */
    Py_ssize_t *slow_len = NULL;
    if (nslow) {
        texts_py = PyList_New(0);
        slow_len = calloc((size_t)nval, sizeof(Py_ssize_t));
        if (!texts_py || !slow_len) { PyErr_NoMemory(); free(slow_len); goto out; }
        for (Py_ssize_t i = 0; i < nval; i++) {
            if (tlen[i] || (keep && !keep[i / m])) continue;
            char *s = precision < 0 ? PyOS_double_to_string(nv[i], 'r', 0, Py_DTSF_ADD_DOT_0, NULL)
                                    : PyOS_double_to_string(nv[i], 'f', precision, 0, NULL);
            if (!s) { free(slow_len); goto out; }
            Py_ssize_t len = (Py_ssize_t)strlen(s);
            /* no negative zero: '-' followed only by zeros and the point */
            if (s[0] == '-' && strspn(s + 1, "0.") == (size_t)(len - 1)) {
                memmove(s, s + 1, (size_t)len);
                len--;
            }
            if (dc) for (Py_ssize_t q = 0; q < len; q++) if (s[q] == '.') s[q] = ',';
            PyObject *b = PyBytes_FromStringAndSize(s, len);
            PyMem_Free(s);
            if (!b || PyList_Append(texts_py, b) < 0) { Py_XDECREF(b); free(slow_len); goto out; }
            tptr[i] = PyBytes_AS_STRING(b);
            slow_len[i] = len;
            Py_DECREF(b);   /* the list keeps it */
        }
    }

    /* output length, then the bytes */
    Py_ssize_t total = 0, prev = 0;
    for (Py_ssize_t r = 0; r < n; r++) {
        const int64_t *bd = bounds + r * width;
        total += bd[0] - prev;
        prev = bd[1];
        if (keep && !keep[r]) continue;
        for (int p = 0; p < npc; p++) {
            int kind = pc[3 * p], a = pc[3 * p + 1], b = pc[3 * p + 2];
            if (kind == 0) total += bd[b] - bd[a];
            else if (kind == 1) {
                Py_ssize_t i = r * m + a;
                total += tlen[i] ? tlen[i] : slow_len[i];
            } else total += 1;
        }
    }
    total += data.len - prev;
    result = PyBytes_FromStringAndSize(NULL, total);
    if (!result) { free(slow_len); goto out; }
    char *o = PyBytes_AS_STRING(result);
    Py_BEGIN_ALLOW_THREADS
    Py_ssize_t pv = 0;
    for (Py_ssize_t r = 0; r < n; r++) {
        const int64_t *bd = bounds + r * width;
        memcpy(o, buf + pv, (size_t)(bd[0] - pv));
        o += bd[0] - pv;
        pv = bd[1];
        if (keep && !keep[r]) continue;
        for (int p = 0; p < npc; p++) {
            int kind = pc[3 * p], a = pc[3 * p + 1], b = pc[3 * p + 2];
            if (kind == 0) {
                memcpy(o, buf + bd[a], (size_t)(bd[b] - bd[a]));
                o += bd[b] - bd[a];
            } else if (kind == 1) {
                Py_ssize_t i = r * m + a;
                Py_ssize_t len = tlen[i] ? tlen[i] : slow_len[i];
                memcpy(o, tptr[i], (size_t)len);
                o += len;
            } else {
                *o++ = (char)sep;
            }
        }
    }
    memcpy(o, buf + pv, (size_t)(data.len - pv));
    Py_END_ALLOW_THREADS
    free(slow_len);
out:
    free(slots);
    free(tlen);
    free(tptr);
    Py_XDECREF(texts_py);
    PyBuffer_Release(&data); PyBuffer_Release(&boundb); PyBuffer_Release(&newb);
    PyBuffer_Release(&keepb); PyBuffer_Release(&pieceb);
    return result;
}
