/*
 * The kernel's one-pass path for affine maps: affine() splits, parses, maps
 * (in the order of rotcli.math.steps) and formats a chunk straight into the
 * bytes object it returns; count_lines() counts a buffer's newlines.
 */

#include "kernel.h"

/* ------------------------------------------------------------------ affine() */

#define MAXK 8

/* What affine() was asked to do, and how far it got (so that it can stop when
 * the output is full, grow it with the GIL, and go on). */
typedef struct {
    const char *buf;
    Py_ssize_t L;
    int delim, need, max_fields, k, m, npc, divide, precision, dc;
    char dsep, sep;
    const int32_t *cols, *pc;
    const double *M, *pre, *post;
    double scale;
    int64_t *f;          /* 4 cuts per field 0..need */
    double *fv;          /* per field: its value, when got[j] */
    uint8_t *isc, *got;  /* per field: a coordinate field; parsed while splitting */
    Py_ssize_t ls, pv, olen, n;   /* next line, first byte not yet copied, output length, rows */
} AffineJob;

enum { AFF_DONE = 0, AFF_DECLINED = 1, AFF_FULL = 2 };

/* Field spans of the line [ls, le) into job->f (raw start, raw end, value
 * start, value end per field, as parse() does); the coordinate fields that
 * are plain numbers are parsed on the way (job->fv, job->got), the others
 * later by parse_number.  0 when a field is missing or the line has more
 * fields than max_fields. */
static int split_fields(AffineJob *job, Py_ssize_t ls, Py_ssize_t le) {
    const char *buf = job->buf;
    int64_t *f = job->f;
    const uint8_t *isc = job->isc;
    int j = 0, need = job->need;
    const char dsep = job->dsep;
    Py_ssize_t rest = -1;   /* where the fields after `need` begin; -1: there are none */
    if (job->delim < 0) {
        Py_ssize_t p = ls;
        while (j <= need) {
            while (p < le && (buf[p] == ' ' || buf[p] == '\t')) p++;
            if (p >= le) break;
            Py_ssize_t s = p;
            job->got[j] = isc[j] && plain_number(buf, s, le, ' ', '\t', dsep, &p, &job->fv[j]);
            if (!job->got[j])
                while (p < le && buf[p] != ' ' && buf[p] != '\t') p++;
            f[4 * j] = f[4 * j + 2] = s;
            f[4 * j + 1] = f[4 * j + 3] = p;
            j++;
        }
        rest = p;
    } else {
        const char dl = (char)job->delim;
        Py_ssize_t p = ls;
        while (j <= need) {
            Py_ssize_t s = p, e = p;
            if (isc[j] && plain_number(buf, s, le, dl, dl, dsep, &e, &job->fv[j])) {
                job->got[j] = 1;
                f[4 * j] = f[4 * j + 2] = s;
                f[4 * j + 1] = f[4 * j + 3] = e;
            } else {
                job->got[j] = 0;
                while (e < le && buf[e] != dl) e++;
                Py_ssize_t vs = s, ve = e;
                while (vs < ve && (buf[vs] == ' ' || buf[vs] == '\t')) vs++;
                while (ve > vs && (buf[ve - 1] == ' ' || buf[ve - 1] == '\t')) ve--;
                f[4 * j] = s; f[4 * j + 1] = e; f[4 * j + 2] = vs; f[4 * j + 3] = ve;
            }
            j++;
            if (e >= le) { p = -1; break; }
            p = e + 1;
        }
        rest = p;
    }
    if (j <= need) return 0;
    if (job->max_fields >= 0 && rest >= 0) {   /* count the fields after `need` */
        int nf = j;
        if (job->delim < 0) {
            for (Py_ssize_t p = rest; p < le; p++)
                if (buf[p] != ' ' && buf[p] != '\t' && (buf[p - 1] == ' ' || buf[p - 1] == '\t'))
                    nf++;
        } else {
            nf++;
            for (Py_ssize_t p = rest; p < le; p++) nf += buf[p] == (char)job->delim;
        }
        if (nf > job->max_fields) return 0;
    }
    return j <= job->max_fields || job->max_fields < 0;
}

/* Lines from job->ls on into out[0, cap), without the GIL. */
static int affine_lines(AffineJob *job, char *out, Py_ssize_t cap) {
    const char *buf = job->buf;
    const Py_ssize_t L = job->L;
    const int k = job->k, m = job->m;
    const int64_t *f = job->f;
    double x[MAXK], y[MAXK];
    while (job->ls < L) {
        Py_ssize_t ls = job->ls;
        const char *nlp = memchr(buf + ls, '\n', (size_t)(L - ls));
        Py_ssize_t nl = nlp - buf;
        Py_ssize_t le = (nl > ls && buf[nl - 1] == '\r') ? nl - 1 : nl;
        Py_ssize_t i = ls;
        while (i < le && (buf[i] == ' ' || buf[i] == '\t')) i++;
        if ((le > ls && buf[ls] == '#') || i == le) {   /* comment or blank: passthrough */
            job->ls = nl + 1;
            continue;
        }
        if (!split_fields(job, ls, le)) return AFF_DECLINED;
        for (int c = 0; c < k; c++) {
            const int32_t col = job->cols[c];
            if (job->got[col]) x[c] = job->fv[col];
            else if (parse_number(buf + f[4 * col + 2], buf + f[4 * col + 3], job->dsep, &x[c])
                     != NUM_OK)
                return AFF_DECLINED;
            if (job->pre) x[c] = x[c] - job->pre[c];
        }
        for (int r = 0; r < m; r++) {   /* the order of rotcli.math.steps */
            const double *row = job->M + r * k;
            double acc = x[0] * row[0];
            for (int c = 1; c < k; c++) acc = acc + x[c] * row[c];
            if (job->scale != 1.0) acc = job->divide ? acc / job->scale : acc * job->scale;
            if (job->post) acc = acc + job->post[r];
            y[r] = acc;
        }
        /* the lines since the last row, then this row by the pieces */
        if (job->olen + (nl + 1 - job->pv) + (Py_ssize_t)m * SLOT + job->npc > cap) return AFF_FULL;
        char *w = out + job->olen;
        memcpy(w, buf + job->pv, (size_t)(ls - job->pv));
        w += ls - job->pv;
        for (int q = 0; q < job->npc; q++) {
            int kind = job->pc[3 * q], a = job->pc[3 * q + 1], b = job->pc[3 * q + 2];
            if (kind == 0) {
                Py_ssize_t sa = a == -1 ? ls : a == -2 ? nl + 1 : f[a];
                Py_ssize_t sb = b == -1 ? ls : b == -2 ? nl + 1 : f[b];
                memcpy(w, buf + sa, (size_t)(sb - sa));
                w += sb - sa;
            } else if (kind == 1) {
                int len = format_value(y[a], job->precision, w);
                if (len == 0) return AFF_DECLINED;
                if (job->dc) for (int t = 0; t < len; t++) if (w[t] == '.') w[t] = ',';
                w += len;
            } else {
                *w++ = job->sep;
            }
        }
        job->olen = w - out;
        job->pv = job->ls = nl + 1;
        job->n++;
    }
    if (job->olen + (L - job->pv) > cap) return AFF_FULL;
    memcpy(out + job->olen, buf + job->pv, (size_t)(L - job->pv));
    job->olen += L - job->pv;
    job->pv = L;
    return AFF_DONE;
}

/* affine(data, delim, decimal_comma, columns, need, max_fields, pieces, matrix, m,
 *        pre, scale, divide, post, precision, sep) -> (bytes, rows) or None
 *
 * parse() and assemble() in one pass, with the map of rotcli.math.steps in
 * between: d = x - pre (when pre is not empty), p_i = ((M_i0*d_0 + M_i1*d_1) +
 * M_i2*d_2) ..., p_i *= scale (or /= scale when divide; nothing when scale == 1),
 * p_i += post_i (when post is not empty).  pieces: int32 triples (kind, a, b)
 * as in assemble(), but a and b are the plan's own cuts (-1 line start, -2 line
 * end after the terminator, 4*j + edge).  None: declined (the same conditions
 * as parse(), plus any number parse() would leave to float() and any value
 * the kernel's formatter leaves to Python): the two-step paths take the chunk.
 * The output is written straight into the bytes object returned (grown with
 * the GIL when a chunk's text gets longer than 1.5 times its input). */
PyObject *k_affine(PyObject *self, PyObject *args) {
    Py_buffer data, colb, pieceb, matb, preb, postb;
    AffineJob job;
    memset(&job, 0, sizeof job);
    int dc, sep;
    if (!PyArg_ParseTuple(args, "y*iiy*iiy*y*iy*diy*ii", &data, &job.delim, &dc, &colb, &job.need,
                          &job.max_fields, &pieceb, &matb, &job.m, &preb, &job.scale, &job.divide,
                          &postb, &job.precision, &sep))
        return NULL;
    job.buf = data.buf;
    job.L = data.len;
    job.cols = colb.buf;
    job.k = (int)(colb.len / 4);
    job.pc = pieceb.buf;
    job.npc = (int)(pieceb.len / 12);
    job.M = matb.buf;
    job.pre = preb.len ? preb.buf : NULL;
    job.post = postb.len ? postb.buf : NULL;
    job.dc = dc;
    job.dsep = dc ? ',' : '.';
    job.sep = (char)sep;
    PyObject *out = NULL, *result = NULL;
    int status = AFF_DECLINED;
    if (job.k < 1 || job.k > MAXK || job.m < 1 || job.m > MAXK ||
            matb.len != (Py_ssize_t)(8 * job.m * job.k) || job.need < 0 ||
            (job.pre && preb.len != 8 * job.k) || (job.post && postb.len != 8 * job.m)) {
        PyErr_SetString(PyExc_ValueError, "affine: bad matrix, offsets or column count");
        goto done;
    }
    size_t nfield = (size_t)job.need + 1;
    job.f = malloc((sizeof(int64_t) * 4 + sizeof(double) + 2) * nfield);
    if (!job.f) { PyErr_NoMemory(); goto done; }
    job.fv = (double *)(job.f + 4 * nfield);
    job.isc = (uint8_t *)(job.fv + nfield);
    job.got = job.isc + nfield;
    memset(job.isc, 0, 2 * nfield);
    for (int c = 0; c < job.k; c++) {
        if (job.cols[c] < 0 || job.cols[c] > job.need) {
            PyErr_SetString(PyExc_ValueError, "affine: a column past `need`");
            goto done;
        }
        job.isc[job.cols[c]] = 1;
    }
    const char *buf = job.buf;
    Py_ssize_t L = job.L;
    if (L == 0 || buf[L - 1] != '\n' || memchr(buf, '"', (size_t)L) != NULL) {
        result = Py_None;
        Py_INCREF(result);
        goto done;
    }
    Py_ssize_t cap = L + L / 2 + 4096;
    out = PyBytes_FromStringAndSize(NULL, cap);
    while (out) {
        char *obuf = PyBytes_AS_STRING(out);
        Py_BEGIN_ALLOW_THREADS
        status = affine_lines(&job, obuf, cap);
        Py_END_ALLOW_THREADS
        if (status != AFF_FULL) break;
        cap *= 2;
        if (_PyBytes_Resize(&out, cap) < 0) break;   /* out is NULL then */
    }
    if (!out) goto done;
    if (status == AFF_DECLINED) {
        result = Py_None;
        Py_INCREF(result);
    } else if (_PyBytes_Resize(&out, job.olen) == 0) {
        result = Py_BuildValue("(On)", out, job.n);
    }
done:
    Py_XDECREF(out);
    free(job.f);
    PyBuffer_Release(&data); PyBuffer_Release(&colb); PyBuffer_Release(&pieceb);
    PyBuffer_Release(&matb); PyBuffer_Release(&preb); PyBuffer_Release(&postb);
    return result;
}

/* count_lines(data) -> the number of b"\n" bytes, eight bytes at a time */
PyObject *k_count_lines(PyObject *self, PyObject *args) {
    Py_buffer data;
    if (!PyArg_ParseTuple(args, "y*", &data)) return NULL;
    const unsigned char *p = data.buf;
    Py_ssize_t len = data.len, i = 0, count = 0;
    const uint64_t low7 = 0x7f7f7f7f7f7f7f7fULL, nls = 0x0a0a0a0a0a0a0a0aULL;
    Py_BEGIN_ALLOW_THREADS
    while (i + 8 <= len) {
        /* up to 255 words per byte-wise sum: each byte of acc counts to at most 255 */
        uint64_t acc = 0;
        Py_ssize_t stop = i + 8 * 255 < len ? i + 8 * 255 : len;
        for (; i + 8 <= stop; i += 8) {
            uint64_t w;
            memcpy(&w, p + i, 8);
            w ^= nls;                                   /* a newline byte is now 0 */
            uint64_t t = ((w & low7) + low7) | w;       /* high bit clear only for 0 bytes */
            acc += (~t >> 7) & 0x0101010101010101ULL;
        }
        /* bytes -> 16-bit lanes (each <= 510), then the sum of the four lanes */
        acc = (acc & 0x00ff00ff00ff00ffULL) + ((acc >> 8) & 0x00ff00ff00ff00ffULL);
        count += (Py_ssize_t)((acc * 0x0001000100010001ULL) >> 48);
    }
    for (; i < len; i++) count += p[i] == '\n';
    Py_END_ALLOW_THREADS
    PyBuffer_Release(&data);
    return PyLong_FromSsize_t(count);
}
