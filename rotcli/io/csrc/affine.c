/*
 * The kernel's one-pass path for affine maps: affine() splits, parses, maps
 * (in the order of rotcli.math.steps) and formats a chunk straight into the
 * bytes object it returns; count_lines() counts a buffer's newlines.
 */

#include "fields.h"
#include "kernel.h"

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

/* ------------------------------------------------------------------ affine() */

#define MAXK 8

/* What affine() was asked to do, and how far it got (so that it can stop when
 * the output is full, grow it with the GIL, and go on). */
typedef struct {
    Fields fl;           /* the split; its isc marks the coordinate fields */
    const char *buf;
    Py_ssize_t L;
    int k, m, npc, divide, precision, dc;
    int ends;            /* f[ends], f[ends + 1]: this line's start and end (after its b"\n") */
    char sep;
    const int32_t *cols, *pc;
    const double *M, *pre, *post;
    double scale;
    Py_ssize_t ls, pv, olen, n;   /* next line, first byte not yet copied, output length, rows */
} AffineJob;

enum { AFF_DONE = 0, AFF_DECLINED = 1, AFF_FULL = 2 };

/* n bytes from src to dst; up to 16 by one fixed-size copy (no call), which may
 * write up to 16 bytes past dst + n: the caller's reserve has room for it. */
static inline void copy_short(char *dst, const char *src, Py_ssize_t n, const char *src_end) {
    if (n <= 16 && src + 16 <= src_end) memcpy(dst, src, 16);
    else memcpy(dst, src, (size_t)n);
}

/* The first b"\n" in [p, end) (there is one: the chunk ends with it): in the
 * first 64 bytes 16 at a time (a point line is short: no call), then memchr. */
static inline const char *find_newline(const char *p, const char *end) {
#if defined(__SSE2__)
    const __m128i nl16 = _mm_set1_epi8('\n');
    for (int block = 0; block < 4 && p + 16 <= end; block++, p += 16) {
        int hits = _mm_movemask_epi8(_mm_cmpeq_epi8(_mm_loadu_si128((const __m128i *)p), nl16));
        if (hits) return p + __builtin_ctz((unsigned)hits);
    }
#endif
    return memchr(p, '\n', (size_t)(end - p));
}

/* Lines from job->ls on into out[0, cap), without the GIL. */
static int affine_lines(AffineJob *job, char *out, Py_ssize_t cap) {
    const char *buf = job->buf;
    const Py_ssize_t L = job->L;
    const int k = job->k, m = job->m;
    int64_t *f = job->fl.f;
    const uint8_t *got = job->fl.got;
    const double *fv = job->fl.fv, *pre = job->pre, *post = job->post, *M = job->M;
    const double scale = job->scale;
    const int divide = job->divide, precision = job->precision, npc = job->npc;
    const int32_t *cols = job->cols, *pc = job->pc;
    const int dc = job->dc, ends = job->ends;
    const char sep = job->sep, dsep = job->fl.dsep;
    double x[MAXK], y[MAXK];
    /* the progress in locals (the byte stores below may alias *job), kept in
     * *job when this returns */
    Py_ssize_t ls = job->ls, pv = job->pv, olen = job->olen, n = job->n;
    int status = AFF_DONE;
    while (ls < L) {
        const char *nlp = find_newline(buf + ls, buf + L);
        Py_ssize_t nl = nlp - buf;
        Py_ssize_t le = (nl > ls && buf[nl - 1] == '\r') ? nl - 1 : nl;
        Py_ssize_t i = ls;
        while (i < le && (buf[i] == ' ' || buf[i] == '\t')) i++;
        if ((le > ls && buf[ls] == '#') || i == le) {   /* comment or blank: passthrough */
            ls = nl + 1;
            continue;
        }
        if (!split_fields(&job->fl, ls, le)) { status = AFF_DECLINED; goto stop; }
        for (int c = 0; c < k; c++) {
            const int32_t col = cols[c];
            if (got[col]) x[c] = fv[col];
            else if (parse_number(buf + f[4 * col + 2], buf + f[4 * col + 3], dsep, &x[c])
                     != NUM_OK) { status = AFF_DECLINED; goto stop; }
            if (pre) x[c] = x[c] - pre[c];
        }
        for (int r = 0; r < m; r++) {   /* the order of rotcli.math.steps */
            const double *row = M + r * k;
            double acc = x[0] * row[0];
            for (int c = 1; c < k; c++) acc = acc + x[c] * row[c];
            if (scale != 1.0) acc = divide ? acc / scale : acc * scale;
            if (post) acc = acc + post[r];
            y[r] = acc;
        }
        /* the lines since the last row, then this row by the pieces */
        /* + 16: copy_short may write that far past the text */
        if (olen + (nl + 1 - pv) + (Py_ssize_t)m * SLOT + npc + 16 > cap) {
            status = AFF_FULL;
            goto stop;
        }
        char *w = out + olen;
        f[ends] = ls;           /* the cuts -1 and -2 of the pieces */
        f[ends + 1] = nl + 1;
        if (ls > pv) memcpy(w, buf + pv, (size_t)(ls - pv));
        w += ls - pv;
        for (int q = 0; q < npc; q++) {
            int kind = pc[3 * q], a = pc[3 * q + 1], b = pc[3 * q + 2];
            if (kind == 0) {
                Py_ssize_t sa = f[a], sb = f[b];   /* a cut, or the line's ends above */
                copy_short(w, buf + sa, sb - sa, buf + L);
                w += sb - sa;
            } else if (kind == 1) {
                int len = format_value(y[a], precision, w);
                if (len == 0) { status = AFF_DECLINED; goto stop; }
                if (dc) for (int t = 0; t < len; t++) if (w[t] == '.') w[t] = ',';
                w += len;
            } else {
                *w++ = sep;
            }
        }
        olen = w - out;
        pv = ls = nl + 1;
        n++;
    }
    if (olen + (L - pv) > cap) {
        status = AFF_FULL;
    } else {
        memcpy(out + olen, buf + pv, (size_t)(L - pv));
        olen += L - pv;
        pv = L;
    }
stop:
    job->ls = ls; job->pv = pv; job->olen = olen; job->n = n;
    return status;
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
 * the GIL when a chunk's text gets longer than 1.5 times its input, twice
 * it without a precision). */
PyObject *k_affine(PyObject *self, PyObject *args) {
    Py_buffer data, colb, pieceb, matb, preb, postb;
    AffineJob job;
    memset(&job, 0, sizeof job);
    int dc, sep;
    if (!PyArg_ParseTuple(args, "y*iiy*iiy*y*iy*diy*ii", &data, &job.fl.delim, &dc, &colb, &job.fl.need,
                          &job.fl.max_fields, &pieceb, &matb, &job.m, &preb, &job.scale, &job.divide,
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
    job.fl.dsep = dc ? ',' : '.';
    job.fl.buf = job.buf;
    job.sep = (char)sep;
    PyObject *out = NULL, *result = NULL;
    int status = AFF_DECLINED;
    if (job.k < 1 || job.k > MAXK || job.m < 1 || job.m > MAXK ||
            matb.len != (Py_ssize_t)(8 * job.m * job.k) || job.fl.need < 0 ||
            (job.pre && preb.len != 8 * job.k) || (job.post && postb.len != 8 * job.m)) {
        PyErr_SetString(PyExc_ValueError, "affine: bad matrix, offsets or column count");
        goto done;
    }
    /* one block: the cuts (4 per field, then the line's two ends), the values,
     * the pieces with the ends' cuts -1 and -2 made indices of f, the flags */
    size_t nfield = (size_t)job.fl.need + 1, npc = (size_t)job.npc;
    job.fl.f = malloc(sizeof(int64_t) * (4 * nfield + 2) + sizeof(double) * nfield +
                      sizeof(int32_t) * 3 * npc + 2 * nfield);
    if (!job.fl.f) { PyErr_NoMemory(); goto done; }
    job.ends = (int)(4 * nfield);
    job.fl.fv = (double *)(job.fl.f + 4 * nfield + 2);
    int32_t *pieces = (int32_t *)(job.fl.fv + nfield);
    uint8_t *isc = (uint8_t *)(pieces + 3 * npc);
    job.fl.isc = isc;
    job.fl.got = isc + nfield;
    memset(isc, 0, 2 * nfield);
    for (size_t q = 0; q < 3 * npc; q += 3) {
        int32_t kind = job.pc[q], a = job.pc[q + 1], b = job.pc[q + 2];
        int ok = kind == 2 || (kind == 1 && a >= 0 && a < job.m);
        if (kind == 0) {
            a = a == -1 ? job.ends : a == -2 ? job.ends + 1 : a;
            b = b == -1 ? job.ends : b == -2 ? job.ends + 1 : b;
            ok = a >= 0 && a <= job.ends + 1 && b >= 0 && b <= job.ends + 1;
        }
        if (!ok) {
            PyErr_SetString(PyExc_ValueError, "affine: a piece's kind, cut or value is out of range");
            goto done;
        }
        pieces[q] = kind; pieces[q + 1] = a; pieces[q + 2] = b;
    }
    job.pc = pieces;
    for (int c = 0; c < job.k; c++) {
        if (job.cols[c] < 0 || job.cols[c] > job.fl.need) {
            PyErr_SetString(PyExc_ValueError, "affine: a column past `need`");
            goto done;
        }
        isc[job.cols[c]] = 1;
    }
    const char *buf = job.buf;
    Py_ssize_t L = job.L;
    if (L == 0 || buf[L - 1] != '\n' || memchr(buf, '"', (size_t)L) != NULL) {
        result = Py_None;
        Py_INCREF(result);
        goto done;
    }
    /* room for the text at once, mostly: shortest round-trip texts of computed
     * values have ~17 digits (a point file's ~1.6 times its input), fixed
     * decimals seldom more than 1.5 times (growing costs a copy of the output) */
    Py_ssize_t cap = (job.precision < 0 ? 2 * L : L + L / 2) + 4096;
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
    free(job.fl.f);
    PyBuffer_Release(&data); PyBuffer_Release(&colb); PyBuffer_Release(&pieceb);
    PyBuffer_Release(&matb); PyBuffer_Release(&preb); PyBuffer_Release(&postb);
    return result;
}

/* count_lines(data) -> the number of b"\n" bytes: sixteen bytes at a time with
 * SSE2 (every x86-64 has it), else eight at a time in a 64-bit word */
PyObject *k_count_lines(PyObject *self, PyObject *args) {
    Py_buffer data;
    if (!PyArg_ParseTuple(args, "y*", &data)) return NULL;
    const unsigned char *p = data.buf;
    Py_ssize_t len = data.len, i = 0, count = 0;
    const uint64_t low7 = 0x7f7f7f7f7f7f7f7fULL, nls = 0x0a0a0a0a0a0a0a0aULL;
    Py_BEGIN_ALLOW_THREADS
#if defined(__SSE2__)
    const __m128i nl16 = _mm_set1_epi8('\n'), zero = _mm_setzero_si128();
    while (i + 16 <= len) {
        /* up to 255 blocks per byte-wise sum: a match subtracts -1 (0xff) from its lane */
        __m128i acc = zero;
        Py_ssize_t stop = i + 16 * 255 < len ? i + 16 * 255 : len;
        for (; i + 16 <= stop; i += 16) {
            __m128i block = _mm_loadu_si128((const __m128i *)(p + i));
            acc = _mm_sub_epi8(acc, _mm_cmpeq_epi8(block, nl16));
        }
        __m128i sums = _mm_sad_epu8(acc, zero);   /* the two halves' byte sums */
        count += (Py_ssize_t)(_mm_cvtsi128_si64(sums) +
                              _mm_cvtsi128_si64(_mm_unpackhi_epi64(sums, sums)));
    }
#endif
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
