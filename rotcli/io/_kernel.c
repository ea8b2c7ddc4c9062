/*
 * rotcli.io._kernel -- the compiled path of the point-file engine.
 *
 * Two functions, each working on one chunk of whole lines and releasing the
 * GIL for its main loop (so chunks run on threads in parallel):
 *
 *   parse(...)    split the lines, locate the fields and edit cuts of every
 *                 data line, parse the coordinate fields into doubles.
 *   assemble(...) format the new values and rebuild the chunk: passthrough
 *                 lines, and each kept row by the edit plan's pieces.
 *
 * Exactness (the contract of rotcli.io.numtext):
 *   - A number read equals Python's float() of its text.  Fast path: at most
 *     19 significant digits w and a decimal exponent e; w <= 2^53, |e| <= 22
 *     is one correctly rounded IEEE operation (Clinger), otherwise the exact
 *     ratio w*10^e (or w/10^-e) is rounded with 128-bit integers.  Anything
 *     else that matches the grammar (more digits, far exponents, inf, nan) is
 *     parsed afterwards, with the GIL, by PyOS_string_to_double -- the very
 *     function behind float(), locale-independent.
 *   - Text written is repr(v) (precision < 0) or '%.Nf' % v, except that a
 *     negative zero (and a negative value that rounds to zero) is written
 *     without its sign.  repr: the shortest digits that read back to v, the
 *     nearest of them to v, ties to even, found with exact 128-bit integer
 *     arithmetic on the rounding interval; for 2^-13 <= |v| < 1e16 (Python's
 *     fixed notation).  '%.Nf': the exact binary value m*2^e times 10^N,
 *     rounded half-to-even with 128-bit integers (never rint(v*10^N)).
 *     Values outside those ranges are formatted by PyOS_double_to_string,
 *     the function behind repr() and '%'.
 *   - No strtod or printf: nothing here depends on the C locale.
 *   - Built with -ffp-contract=off: no fused multiply-add anywhere.
 *
 * Declining: parse returns -1 when the chunk is not one it takes (a quote, a
 * line without the needed fields, text that is not a number, a number out of
 * range, no final newline).  The caller then hands the chunk to the numpy or
 * reference path, which produce the same bytes and the error messages.
 */

#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <math.h>
#include <stdint.h>
#include <string.h>

typedef unsigned __int128 u128;

/* ------------------------------------------------------------------ powers of ten */

static u128 P10[39];      /* 10^0 .. 10^38 as 128-bit integers */
static double D10[23];    /* 10^0 .. 10^22, exact doubles */

static void init_tables(void) {
    u128 p = 1;
    double d = 1.0;
    for (int i = 0; i < 39; i++) {
        P10[i] = p;
        p *= 10;
    }
    for (int i = 0; i < 23; i++) {
        D10[i] = d;
        d *= 10.0;   /* exact up to 10^22 */
    }
}

static int bitlen128(u128 x) {
    uint64_t hi = (uint64_t)(x >> 64), lo = (uint64_t)x;
    if (hi) return 128 - __builtin_clzll(hi);
    if (lo) return 64 - __builtin_clzll(lo);
    return 0;
}

/* ------------------------------------------------------------------ parsing */

/* num / den correctly rounded to a double (round half to even); num, den > 0,
 * bitlen(den) <= 73 and the result a normal double. */
static double ratio_to_double(u128 num, u128 den) {
    int s = 55 - (bitlen128(num) - bitlen128(den));
    u128 n2 = num, d2 = den;
    if (s >= 0) n2 <<= s; else d2 <<= -s;
    u128 q = n2 / d2, r = n2 % d2;          /* q in [2^54, 2^56) */
    int drop = bitlen128(q) - 53;           /* 2 or 3 bits below the mantissa */
    uint64_t mant = (uint64_t)(q >> drop);
    u128 rem = q & (((u128)1 << drop) - 1), half = (u128)1 << (drop - 1);
    if (rem > half || (rem == half && (r != 0 || (mant & 1)))) mant++;
    return ldexp((double)mant, drop - s);
}

enum { NUM_OK = 0, NUM_LATER = 1, NUM_BAD = 2 };

static int lower_eq(const char *p, const char *end, const char *word) {
    size_t n = strlen(word);
    if ((size_t)(end - p) != n) return 0;
    for (size_t i = 0; i < n; i++) {
        char c = p[i];
        if (c >= 'A' && c <= 'Z') c += 32;
        if (c != word[i]) return 0;
    }
    return 1;
}

/* Parse [p, end) by the grammar of rotcli.io.numtext.  NUM_OK: *out is
 * float(text).  NUM_LATER: valid text whose value needs float() (with the
 * GIL).  NUM_BAD: not a number (the chunk is declined). */
static int parse_number(const char *p, const char *end, char dsep, double *out) {
    int neg = 0;
    if (p < end && (*p == '-' || *p == '+')) {
        neg = *p == '-';
        p++;
    }
    if (p < end && ((*p | 32) == 'i' || (*p | 32) == 'n')) {
        if (lower_eq(p, end, "inf") || lower_eq(p, end, "infinity") || lower_eq(p, end, "nan"))
            return NUM_LATER;
        return NUM_BAD;
    }
    uint64_t w = 0;
    int sig = 0, digits = 0, e10 = 0, inexact = 0;
    while (p < end && (unsigned)(*p - '0') < 10) {
        int d = *p - '0';
        digits++;
        if (sig < 19) {
            if (sig || d) { w = w * 10 + d; sig++; }
        } else {
            e10++;          /* a digit beyond 19: the value needs float() */
            inexact = 1;
        }
        p++;
    }
    if (p < end && *p == dsep) {
        p++;
        while (p < end && (unsigned)(*p - '0') < 10) {
            int d = *p - '0';
            digits++;
            if (sig < 19) {
                if (sig || d) { w = w * 10 + d; sig++; }
                e10--;
            } else {
                inexact = 1;
            }
            p++;
        }
    }
    if (!digits) return NUM_BAD;
    if (p < end && (*p == 'e' || *p == 'E')) {
        p++;
        int eneg = 0, ed = 0;
        long ev = 0;
        if (p < end && (*p == '-' || *p == '+')) { eneg = *p == '-'; p++; }
        while (p < end && (unsigned)(*p - '0') < 10) {
            if (ev < 100000) ev = ev * 10 + (*p - '0');
            ed++;
            p++;
        }
        if (!ed) return NUM_BAD;
        e10 += eneg ? -(int)ev : (int)ev;
    }
    if (p != end) return NUM_BAD;
    if (w == 0 && !inexact) {   /* 0, 0.000, 0e999: a signed zero */
        *out = neg ? -0.0 : 0.0;
        return NUM_OK;
    }
    if (inexact) return NUM_LATER;
    double v;
    if (w <= (1ULL << 53) && e10 >= -22 && e10 <= 22) {
        v = e10 >= 0 ? (double)w * D10[e10] : (double)w / D10[-e10];
    } else if (e10 >= 0 && e10 <= 19) {
        v = ratio_to_double((u128)w * P10[e10], 1);
    } else if (e10 < 0 && e10 >= -21) {
        v = ratio_to_double(w, P10[-e10]);
    } else {
        return NUM_LATER;
    }
    *out = neg ? -v : v;
    return NUM_OK;
}

/* ------------------------------------------------------------------ formatting */

static const char DIG2[] =
    "00010203040506070809101112131415161718192021222324252627282930313233343536373839"
    "40414243444546474849505152535455565758596061626364656667686970717273747576777879"
    "8081828384858687888990919293949596979899";

/* Decimal digits of x, at least `width` (zero-padded), written at buf; returns the count. */
static int write_u64(char *buf, uint64_t x, int width) {
    char tmp[24];
    int n = 0;
    while (x >= 100) {
        int r = (int)(x % 100);
        x /= 100;
        tmp[n++] = DIG2[2 * r + 1];
        tmp[n++] = DIG2[2 * r];
    }
    if (x >= 10) {
        tmp[n++] = DIG2[2 * x + 1];
        tmp[n++] = DIG2[2 * x];
    } else if (x > 0 || n == 0) {
        tmp[n++] = (char)('0' + x);
    }
    while (n < width) tmp[n++] = '0';
    for (int i = 0; i < n; i++) buf[i] = tmp[n - 1 - i];
    return n;
}

/* "ip.fp" with `nd` decimals (none and no point when nd == 0), sign first. */
static int write_fixed(char *buf, int neg, uint64_t ip, uint64_t fp, int nd) {
    int n = 0;
    if (neg) buf[n++] = '-';
    n += write_u64(buf + n, ip, 1);
    if (nd > 0) {
        buf[n++] = '.';
        n += write_u64(buf + n, fp, nd);
    }
    return n;
}

/* repr(v) for 2^-13 <= |v| < 1e16 into buf; returns its length, or 0 when the
 * value is outside that range (the caller uses PyOS_double_to_string). */
static int repr_fixed_range(double v, char *buf) {
    uint64_t bits;
    memcpy(&bits, &v, 8);
    int neg = (int)(bits >> 63);
    int be = (int)((bits >> 52) & 0x7ff);
    uint64_t frac = bits & ((1ULL << 52) - 1);
    int e2 = be - 1023;                       /* |v| in [2^e2, 2^(e2+1)) */
    if (be == 0 || e2 < -13 || e2 > 53) return 0;
    uint64_t m = frac | (1ULL << 52);
    int e = be - 1075;                        /* |v| = m * 2^e */
    /* The values that read back as v: (L, U) / 2^S, with 4m = v * 2^S; the
     * bounds belong to v when m is even (round half to even on reading). */
    int S = 2 - e;                            /* 1 .. 67 */
    int incl = (m & 1) == 0;
    u128 V = (u128)(4 * m), U = V + 2, L = (frac == 0 && be > 1) ? V - 1 : V - 2;
    /* j decimals: v * 10^j in [1e17, 2e18), so the interval holds many integers */
    int fl = (e2 * 78913) >> 18;              /* floor(e2 * log10(2)) */
    int j = 17 - fl;                          /* 2 .. 21 */
    if (j > 21 || j < 0) return 0;
    u128 Nv = V * P10[j], Nu = U * P10[j], Nl = L * P10[j];   /* < 2^125 */
    u128 mask = ((u128)1 << S) - 1;
    uint64_t b = (uint64_t)(Nu >> S);
    if (!incl && (Nu & mask) == 0) b--;
    uint64_t a = (uint64_t)(Nl >> S);
    if ((Nl & mask) != 0 || !incl) a++;
    /* fewest digits: the largest 10^t with a multiple in [a, b] */
    int t = 0;
    uint64_t P = 1;
    while (t < 19) {
        uint64_t P2 = P * 10;
        if ((b / P2) * P2 < a) break;
        P = P2;
        t++;
    }
    /* the multiple of P nearest to x = Nv / 2^S (ties to even), kept in [a, b] */
    uint64_t xi = (uint64_t)(Nv >> S);
    u128 fr = Nv & mask, half = (u128)1 << (S - 1);
    uint64_t q = xi / P, R = xi % P;
    int up;
    if (2 * R + 2 <= P) up = 0;
    else if (2 * R > P) up = 1;
    else if (2 * R == P) up = fr != 0 ? 1 : (int)(q & 1);
    else up = fr > half ? 1 : fr < half ? 0 : (int)(q & 1);    /* 2R + 1 == P */
    uint64_t D = (q + (uint64_t)up) * P;
    if (D > b) D -= P;
    if (D < a) D += P;
    /* D * 10^-j, with j - t decimals (at least one: repr writes "12.0") */
    uint64_t pj = (uint64_t)P10[j];
    uint64_t ip = D / pj, fp = D % pj;
    if (ip >= 10000000000000000ULL) return 0;   /* rounds to 1e16: exponent notation */
    int nd = j - t;
    if (nd <= 0) return write_fixed(buf, neg, ip, 0, 1);
    return write_fixed(buf, neg, ip, fp / P, nd);
}

/* '%.Nf' % v (0 <= p <= 22, finite v) into buf; returns the length, or 0 when
 * the rounded value does not fit in 64 bits (the caller falls back). */
static int fixed(double v, int p, char *buf) {
    uint64_t bits;
    memcpy(&bits, &v, 8);
    int neg = (int)(bits >> 63);
    int be = (int)((bits >> 52) & 0x7ff);
    uint64_t m = bits & ((1ULL << 52) - 1);
    int e;
    if (be == 0) e = -1074; else { m |= 1ULL << 52; e = be - 1075; }
    u128 num = (u128)m * P10[p];             /* < 2^128 for p <= 22 */
    u128 q;
    if (e >= 0) {
        if (num != 0 && bitlen128(num) + e > 64) return 0;
        q = num << e;
    } else if (-e >= 128) {
        q = 0;                                  /* num < 2^127 <= half: rounds to 0 */
    } else {
        int sh = -e;
        q = num >> sh;
        u128 rem = num & (((u128)1 << sh) - 1), half = (u128)1 << (sh - 1);
        if (rem > half || (rem == half && (q & 1))) q++;
    }
    if (q >> 64) return 0;
    uint64_t Q = (uint64_t)q;
    if (Q == 0) neg = 0;                        /* no negative zero */
    if (p <= 19) {
        uint64_t pp = (uint64_t)P10[p];
        return write_fixed(buf, neg, Q / pp, Q % pp, p);
    }
    return write_fixed(buf, neg, 0, Q, p);      /* 10^p > 2^64 > Q */
}

#define SLOT 48   /* bytes per formatted value: '%.22f' of a 64-bit integer part fits */

/* One value's text into slot; returns its length, 0 = needs Python. */
static int format_value(double v, int precision, char *slot) {
    if (v != v) { memcpy(slot, "nan", 3); return 3; }
    if (isinf(v)) {
        if (v > 0) { memcpy(slot, "inf", 3); return 3; }
        memcpy(slot, "-inf", 4);
        return 4;
    }
    if (precision < 0) {
        if (v == 0) { memcpy(slot, "0.0", 3); return 3; }   /* -0.0 too */
        return repr_fixed_range(v, slot);
    }
    if (precision > 22) return 0;
    return fixed(v, precision, slot);
}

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
static PyObject *k_parse(PyObject *self, PyObject *args) {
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
        /* fields 0..need: raw and value spans */
        int j = 0;
        if (delim < 0) {
            Py_ssize_t p = ls;
            while (j <= need) {
                while (p < le && (buf[p] == ' ' || buf[p] == '\t')) p++;
                if (p >= le) break;
                Py_ssize_t s = p;
                while (p < le && buf[p] != ' ' && buf[p] != '\t') p++;
                f[4 * j] = f[4 * j + 2] = s;
                f[4 * j + 1] = f[4 * j + 3] = p;
                j++;
            }
        } else {
            Py_ssize_t p = ls;
            while (j <= need) {
                Py_ssize_t s = p;
                const char *dp = memchr(buf + p, delim, (size_t)(le - p));
                Py_ssize_t e = dp ? dp - buf : le;
                Py_ssize_t vs = s, ve = e;
                while (vs < ve && (buf[vs] == ' ' || buf[vs] == '\t')) vs++;
                while (ve > vs && (buf[ve - 1] == ' ' || buf[ve - 1] == '\t')) ve--;
                f[4 * j] = s; f[4 * j + 1] = e; f[4 * j + 2] = vs; f[4 * j + 3] = ve;
                j++;
                if (!dp) break;
                p = e + 1;
            }
        }
        if (j <= need || n >= nmax) { declined = 1; break; }   /* a missing field */
        if (max_fields >= 0) {   /* more fields than the header: the reference path says so */
            int nf = 0;
            if (delim < 0) {
                for (Py_ssize_t p = ls; p < le; p++)
                    if (buf[p] != ' ' && buf[p] != '\t' && (p == ls || buf[p - 1] == ' ' || buf[p - 1] == '\t'))
                        nf++;
            } else {
                nf = 1;
                for (Py_ssize_t p = ls; p < le; p++) nf += buf[p] == (char)delim;
            }
            if (nf > max_fields) { declined = 1; break; }
        }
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
static PyObject *k_assemble(PyObject *self, PyObject *args) {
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

/* format(values float64 buffer, precision, decimal_comma) -> list of str
 * (the kernel's formatter alone, for tests and the formatting benchmark). */
static PyObject *k_format(PyObject *self, PyObject *args) {
    Py_buffer vb;
    int precision;
    if (!PyArg_ParseTuple(args, "y*i", &vb, &precision)) return NULL;
    Py_ssize_t nval = vb.len / 8;
    const double *v = vb.buf;
    PyObject *out = PyList_New(nval);
    char slot[SLOT];
    for (Py_ssize_t i = 0; out && i < nval; i++) {
        int len = format_value(v[i], precision, slot);
        PyObject *s = len ? PyUnicode_FromStringAndSize(slot, len) : (Py_INCREF(Py_None), Py_None);
        if (!s) { Py_CLEAR(out); break; }
        PyList_SET_ITEM(out, i, s);
    }
    PyBuffer_Release(&vb);
    return out;
}

/* check_format(values float64 buffer, precision) -> (checked, fallback, first mismatch index or -1)
 * Compares the kernel's text with Python's own (PyOS_double_to_string, negative
 * zero stripped) for every value, without building Python strings: the
 * >= 1e8-value formatting check of tests/bench. */
static PyObject *k_check_format(PyObject *self, PyObject *args) {
    Py_buffer vb;
    int precision;
    if (!PyArg_ParseTuple(args, "y*i", &vb, &precision)) return NULL;
    Py_ssize_t nval = vb.len / 8, slow = 0, bad = -1;
    const double *v = vb.buf;
    char slot[SLOT];
    for (Py_ssize_t i = 0; i < nval; i++) {
        int len = format_value(v[i], precision, slot);
        if (!len) { slow++; continue; }
        char *s = precision < 0 ? PyOS_double_to_string(v[i], 'r', 0, Py_DTSF_ADD_DOT_0, NULL)
                                : PyOS_double_to_string(v[i], 'f', precision, 0, NULL);
        if (!s) { PyBuffer_Release(&vb); return NULL; }
        size_t sl = strlen(s);
        const char *t = s;
        if (s[0] == '-' && strspn(s + 1, "0.") == sl - 1) { t++; sl--; }
        int same = sl == (size_t)len && memcmp(t, slot, sl) == 0;
        PyMem_Free(s);
        if (!same) { bad = i; break; }
    }
    PyBuffer_Release(&vb);
    return Py_BuildValue("nnn", nval, slow, bad);
}

static PyMethodDef methods[] = {
    {"parse", k_parse, METH_VARARGS, "Split and parse a chunk (see the C source)."},
    {"assemble", k_assemble, METH_VARARGS, "Format new values and rebuild a chunk."},
    {"format", k_format, METH_VARARGS, "The kernel's number texts (None: Python formats it)."},
    {"check_format", k_check_format, METH_VARARGS, "Kernel texts against Python's, in bulk."},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module = {PyModuleDef_HEAD_INIT, "_kernel",
                                    "The compiled path of rotcli's point-file engine.", -1,
                                    methods};

PyMODINIT_FUNC PyInit__kernel(void) {
    init_tables();
    return PyModule_Create(&module);
}
