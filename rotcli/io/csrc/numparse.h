/* Number parsing equal to float() -- part of numtext.h, which includes it
 * after the definitions both parts share (its header comment states the
 * exactness contract). */

#ifndef ROTCLI_NUMPARSE_H
#define ROTCLI_NUMPARSE_H

/* ------------------------------------------------------------------ parsing */

/* num / den correctly rounded to a double (round half to even); num, den > 0,
 * bitlen(den) <= 73 and the result a normal double. */
static inline double ratio_to_double(u128 num, u128 den) {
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

static inline int lower_eq(const char *p, const char *end, const char *word) {
    size_t n = strlen(word);
    if ((size_t)(end - p) != n) return 0;
    for (size_t i = 0; i < n; i++) {
        char c = p[i];
        if (c >= 'A' && c <= 'Z') c += 32;
        if (c != word[i]) return 0;
    }
    return 1;
}

/* w * 10^e10 with a sign, correctly rounded: NUM_OK, or NUM_LATER when the
 * value needs float() (an exponent too far for the 128-bit ratio). */
ALWAYS_INLINE int finish_number(uint64_t w, int e10, int neg, double *out) {
    if (w == 0) {   /* 0, 0.000, 0e999: a signed zero */
        *out = neg ? -0.0 : 0.0;
        return NUM_OK;
    }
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

/* Parse [p, end) by the grammar of rotcli.io.numtext.  NUM_OK: *out is
 * float(text).  NUM_LATER: valid text whose value needs float() (with the
 * GIL).  NUM_BAD: not a number (the chunk is declined). */
static inline int parse_number(const char *p, const char *end, char dsep, double *out) {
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
    if (inexact && w != 0) return NUM_LATER;
    return finish_number(w, e10, neg, out);
}

/* A plain number -- [sign] digits [dsep digits], 1 to 19 digits -- starting at
 * p and ending at `le` or at a byte equal to stop1 or stop2: its value (the
 * same as parse_number's) and end; 0 for any other text (then the caller finds
 * the field's end and uses parse_number). */
ALWAYS_INLINE int plain_number(const char *buf, Py_ssize_t p, Py_ssize_t le, char stop1,
                               char stop2, char dsep, Py_ssize_t *endp, double *out) {
    Py_ssize_t q = p;
    int neg = 0;
    if (q < le && (buf[q] == '-' || buf[q] == '+')) {
        neg = buf[q] == '-';
        q++;
    }
    uint64_t w = 0;
    Py_ssize_t d0 = q;
    unsigned d;
    while (q < le && (d = (unsigned)(buf[q] - '0')) < 10) { w = w * 10 + d; q++; }
    int nd = (int)(q - d0), frac = 0;
    if (q < le && buf[q] == dsep) {
        Py_ssize_t f0 = ++q;
        while (q < le && (d = (unsigned)(buf[q] - '0')) < 10) { w = w * 10 + d; q++; }
        frac = (int)(q - f0);
        nd += frac;
    }
    if (nd == 0 || nd > 19) return 0;          /* no digit, or w may have overflowed */
    if (q < le && buf[q] != stop1 && buf[q] != stop2) return 0;
    if (finish_number(w, -frac, neg, out) != NUM_OK) return 0;
    *endp = q;
    return 1;
}

#endif
