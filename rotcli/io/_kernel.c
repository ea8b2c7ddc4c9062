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
static uint64_t U10[20];  /* 10^0 .. 10^19 */

static void init_tables(void) {
    u128 p = 1;
    double d = 1.0;
    for (int i = 0; i < 39; i++) {
        P10[i] = p;
        p *= 10;
    }
    for (int i = 0; i < 20; i++) U10[i] = (uint64_t)P10[i];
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


/* decimal digits of x (0 for x == 0) */
static inline int ndigits_u64(uint64_t x) {
    int n = ((64 - __builtin_clzll(x | 1)) * 1233) >> 12;   /* floor or floor-1 of log10 */
    return n + (x >= U10[n]);
}

/* exactly 8 digits of x < 10^8 just before end: two independent halves */
static inline void put8(char *end, uint32_t x) {
    uint32_t hi = x / 10000, lo = x - hi * 10000;
    uint32_t a = hi / 100, b = hi - a * 100, c = lo / 100, d = lo - c * 100;
    memcpy(end - 8, DIG2 + 2 * a, 2);
    memcpy(end - 6, DIG2 + 2 * b, 2);
    memcpy(end - 4, DIG2 + 2 * c, 2);
    memcpy(end - 2, DIG2 + 2 * d, 2);
}

/* the low n digits of x (zero-padded) written just before end; returns x / 10^n */
static inline uint64_t put_low(char *end, uint64_t x, int n) {
    while (n >= 8) {
        uint64_t q = x / 100000000;
        put8(end, (uint32_t)(x - q * 100000000));
        end -= 8;
        x = q;
        n -= 8;
    }
    while (n >= 2) {
        uint64_t q = x / 100;
        end -= 2;
        memcpy(end, DIG2 + 2 * (x - q * 100), 2);
        x = q;
        n -= 2;
    }
    if (n) {
        uint64_t q = x / 10;
        *--end = (char)('0' + (x - q * 10));
        x = q;
    }
    return x;
}

/* Q * 10^-p as "ip.fp" with p decimals (no point when p == 0), sign first; the length */
static int write_scaled(char *buf, int neg, uint64_t Q, int p) {
    int nq = ndigits_u64(Q);
    int ni = nq > p ? nq - p : 1;
    int len = neg + ni + (p ? p + 1 : 0);
    char *end = buf + len;
    uint64_t ip = put_low(end, Q, p);
    if (p) {
        end -= p;
        *--end = '.';
    }
    put_low(end, ip, ni);
    if (neg) buf[0] = '-';
    return len;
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
    u128 Nv, Nu, Nl;                          /* < 2^125 */
    if (j <= 19) {   /* 64 x 64 -> 128 bits: one multiply each */
        uint64_t pj = U10[j];
        Nv = (u128)(uint64_t)V * pj; Nu = (u128)(uint64_t)U * pj; Nl = (u128)(uint64_t)L * pj;
    } else {
        Nv = V * P10[j]; Nu = U * P10[j]; Nl = L * P10[j];
    }
    u128 mask = ((u128)1 << S) - 1;
    uint64_t b = (uint64_t)(Nu >> S);
    if (!incl && (Nu & mask) == 0) b--;
    uint64_t a = (uint64_t)(Nl >> S);
    if ((Nl & mask) != 0 || !incl) a++;
    /* fewest digits: the largest 10^t with a multiple in [a, b]; then [A, B]
     * are those multiples divided by 10^t (constant divisions only) */
    int t = 0;
    uint64_t A = a, B = b;
    while (t < 19) {
        uint64_t B2 = B / 10, A2 = (A + 9) / 10;
        if (B2 < A2) break;
        A = A2;
        B = B2;
        t++;
    }
    uint64_t c = A;
    if (B > A) {   /* several: the one nearest to x = Nv / 2^S (ties to even) */
        uint64_t xi = (uint64_t)(Nv >> S);
        u128 fr = Nv & mask, half = (u128)1 << (S - 1);
        uint64_t P = U10[t];
        uint64_t q = xi / P, R = xi - q * P;
        int up;
        if (2 * R + 2 <= P) up = 0;
        else if (2 * R > P) up = 1;
        else if (2 * R == P) up = fr != 0 ? 1 : (int)(q & 1);
        else up = fr > half ? 1 : fr < half ? 0 : (int)(q & 1);    /* 2R + 1 == P */
        c = q + (uint64_t)up;
        if (c > B) c--;
        if (c < A) c++;
    }
    /* c * 10^-(j - t): no trailing zero in c (else a multiple of 10^(t+1) was in [a, b]) */
    int nd = j - t;
    if (nd <= 0) {   /* an integer: its digits, then ".0" (repr writes "12.0") */
        int nq = ndigits_u64(c) - nd;
        if (nq > 16) return 0;                       /* 1e16 and up: exponent notation */
        int len = neg + nq;
        char *end = buf + len;
        for (int z = 0; z < -nd; z++) *--end = '0';
        put_low(end, c, nq + nd);
        if (neg) buf[0] = '-';
        buf[len] = '.';
        buf[len + 1] = '0';
        return len + 2;
    }
    if (ndigits_u64(c) - nd > 16) return 0;
    return write_scaled(buf, neg, c, nd);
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
    return write_scaled(buf, neg, Q, p);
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
    int64_t *f;
    Py_ssize_t ls, pv, olen, n;   /* next line, first byte not yet copied, output length, rows */
} AffineJob;

enum { AFF_DONE = 0, AFF_DECLINED = 1, AFF_FULL = 2 };

/* Field spans of the line [ls, le) into job->f (raw start, raw end, value
 * start, value end per field, as parse() does); 0 when a field is missing or
 * the line has more fields than max_fields. */
static int split_fields(AffineJob *job, Py_ssize_t ls, Py_ssize_t le) {
    const char *buf = job->buf;
    int64_t *f = job->f;
    int j = 0, need = job->need;
    Py_ssize_t rest = -1;   /* where the fields after `need` begin; -1: there are none */
    if (job->delim < 0) {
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
        rest = p;
    } else {
        const char dl = (char)job->delim;
        Py_ssize_t p = ls;
        while (j <= need) {
            Py_ssize_t s = p, e = p;
            while (e < le && buf[e] != dl) e++;
            Py_ssize_t vs = s, ve = e;
            while (vs < ve && (buf[vs] == ' ' || buf[vs] == '\t')) vs++;
            while (ve > vs && (buf[ve - 1] == ' ' || buf[ve - 1] == '\t')) ve--;
            f[4 * j] = s; f[4 * j + 1] = e; f[4 * j + 2] = vs; f[4 * j + 3] = ve;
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
            if (parse_number(buf + f[4 * col + 2], buf + f[4 * col + 3], job->dsep, &x[c]) != NUM_OK)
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
static PyObject *k_affine(PyObject *self, PyObject *args) {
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
    job.f = malloc(sizeof(int64_t) * 4 * (size_t)(job.need + 1));
    if (!job.f) { PyErr_NoMemory(); goto done; }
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
static PyObject *k_count_lines(PyObject *self, PyObject *args) {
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
    {"count_lines", k_count_lines, METH_VARARGS, "Newlines in a buffer."},
    {"affine", k_affine, METH_VARARGS, "Parse, map and rebuild a chunk in one pass."},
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
