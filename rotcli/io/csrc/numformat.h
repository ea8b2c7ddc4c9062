/* Number formatting equal to repr() and '%.Nf' -- part of numtext.h, which
 * includes it after the definitions both parts share (its header comment
 * states the exactness contract). */

#ifndef ROTCLI_NUMFORMAT_H
#define ROTCLI_NUMFORMAT_H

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

/* The 8 digits of x < 10^8 (zero-padded) as ASCII bytes of one word, the
 * leading digit in the lowest byte (so that a little-endian store writes
 * them in order): 4-, 2- and 1-digit lanes split with multiplications. */
ALWAYS_INLINE uint64_t digits8_word(uint32_t x) {
    uint64_t hi = x / 10000, lo = x - hi * 10000;
    uint64_t v = hi | (lo << 32);                               /* two 4-digit lanes */
    uint64_t h = ((v * 10486) >> 20) & 0x0000007F0000007FULL;   /* lane / 100 */
    v = h | ((v - h * 100) << 16);                              /* four 2-digit lanes */
    h = ((v * 103) >> 10) & 0x000F000F000F000FULL;              /* lane / 10 */
    v = h | ((v - h * 10) << 8);                                /* eight digits */
    return v | 0x3030303030303030ULL;
}

/* Q / 10^p for p <= 16 by constant divisions (one switch, taken the same way
 * for a whole file) */
ALWAYS_INLINE uint64_t div_pow10(uint64_t Q, int p) {
    switch (p) {
    case 0: return Q;
    case 1: return Q / 10ULL;
    case 2: return Q / 100ULL;
    case 3: return Q / 1000ULL;
    case 4: return Q / 10000ULL;
    case 5: return Q / 100000ULL;
    case 6: return Q / 1000000ULL;
    case 7: return Q / 10000000ULL;
    case 8: return Q / 100000000ULL;
    case 9: return Q / 1000000000ULL;
    case 10: return Q / 10000000000ULL;
    case 11: return Q / 100000000000ULL;
    case 12: return Q / 1000000000000ULL;
    case 13: return Q / 10000000000000ULL;
    case 14: return Q / 100000000000000ULL;
    case 15: return Q / 1000000000000000ULL;
    default: return Q / 10000000000000000ULL;
    }
}

ALWAYS_INLINE void store8(char *w, uint64_t word) { memcpy(w, &word, 8); }

/* Q * 10^-p as "ip.fp" with p decimals (no point when p == 0), sign first; the length */
static inline int write_scaled_slow(char *buf, int neg, uint64_t Q, int p) {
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

/* Q * 10^-p as "ip.fp" with p decimals (no point when p == 0), sign first; the
 * length.  Integer parts up to 8 digits and up to 16 decimals by whole-word
 * stores (which may write up to 8 bytes past the text: callers give each value
 * SLOT bytes); others by write_scaled_slow. */
ALWAYS_INLINE int write_scaled(char *buf, int neg, uint64_t Q, int p) {
    if (p > 16) return write_scaled_slow(buf, neg, Q, p);
    uint64_t ip = div_pow10(Q, p), fr = Q - ip * U10[p];
    if (ip >= 100000000) return write_scaled_slow(buf, neg, Q, p);
    int ni = ip ? ndigits_u64(ip) : 1;
    char *w = buf;
    *w = '-';
    w += neg;
    store8(w, digits8_word((uint32_t)ip) >> (8 * (8 - ni)));
    w += ni;
    if (p) {
        *w++ = '.';
        if (p <= 8) {
            store8(w, digits8_word((uint32_t)fr) >> (8 * (8 - p)));
        } else {
            uint64_t fh = fr / 100000000, fl = fr - fh * 100000000;
            store8(w, digits8_word((uint32_t)fh) >> (8 * (16 - p)));
            store8(w + p - 8, digits8_word((uint32_t)fl));
        }
        w += p;
    }
    return (int)(w - buf);
}

/* repr(v) for 2^-13 <= |v| < 1e16 into buf; returns its length, or 0 when the
 * value is outside that range (the caller uses PyOS_double_to_string). */
static inline int repr_fixed_range(double v, char *buf) {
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
ALWAYS_INLINE int fixed(double v, int p, char *buf) {
    uint64_t bits;
    memcpy(&bits, &v, 8);
    int neg = (int)(bits >> 63);
    int be = (int)((bits >> 52) & 0x7ff);
    uint64_t m = bits & ((1ULL << 52) - 1);
    int e;
    if (be == 0) e = -1074; else { m |= 1ULL << 52; e = be - 1075; }
    /* < 2^128 for p <= 22; one 64 x 64 multiply up to 10^19 */
    u128 num = p <= 19 ? (u128)m * U10[p] : (u128)m * P10[p];
    u128 q;
    if (e < 0 && e > -64) {
        /* the common case (|v| >= 2^-11) in 64-bit halves: the same rounding
         * as below, with shifts known to be under 64 */
        int sh = -e;
        uint64_t lo = (uint64_t)num, hi = (uint64_t)(num >> 64);
        uint64_t add = ((1ULL << (sh - 1)) - 1) + ((lo >> sh) & 1);
        uint64_t sum = lo + add;
        hi += sum < lo;
        if (hi >> sh) return 0;
        uint64_t Q = (sum >> sh) | (hi << (64 - sh));
        if (Q == 0) neg = 0;
        return write_scaled(buf, neg, Q, p);
    }
    if (e >= 0) {
        if (num != 0 && bitlen128(num) + e > 64) return 0;
        q = num << e;
    } else if (-e >= 128) {
        q = 0;                                  /* num < 2^127 <= half: rounds to 0 */
    } else {
        /* round half to even without a branch (its direction is a coin toss):
         * num + (half - 1) + (the kept lowest bit) carries into bit sh exactly
         * when the dropped part is over half, or half and the kept part odd;
         * no overflow: num < 2^126.1, half <= 2^126 */
        int sh = -e;
        u128 odd = (num >> sh) & 1;
        q = (num + ((((u128)1) << (sh - 1)) - 1) + odd) >> sh;
    }
    if (q >> 64) return 0;
    uint64_t Q = (uint64_t)q;
    if (Q == 0) neg = 0;                        /* no negative zero */
    return write_scaled(buf, neg, Q, p);
}

#define SLOT 48   /* bytes per formatted value: '%.22f' of a 64-bit integer part fits */

/* One value's text into slot; returns its length, 0 = needs Python. */
static inline int format_value(double v, int precision, char *slot) {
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

#endif
