/*
 * Number text of rotcli's C kernel: parsing equal to Python's float(), and
 * formatting equal to repr() and '%.Nf' (no negative zero): the parts are
 * numparse.h and numformat.h, included at the end of this file.  Header-only
 * (static inline) so that each part of the kernel inlines it in its loops.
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
 */

#ifndef ROTCLI_NUMTEXT_H
#define ROTCLI_NUMTEXT_H

#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <math.h>
#include <stdint.h>
#include <string.h>

typedef unsigned __int128 u128;

/* The per-value functions of the loops: gcc left some of them as calls
 * (measured: inlined, a chunk takes ~6 % less time). */
#if defined(__GNUC__)
#define ALWAYS_INLINE static inline __attribute__((always_inline))
#else
#define ALWAYS_INLINE static inline
#endif

/* powers of ten, filled by init_tables() (tables.c) when the module loads */
extern u128 P10[39];      /* 10^0 .. 10^38 as 128-bit integers */
extern double D10[23];    /* 10^0 .. 10^22, exact doubles */
extern uint64_t U10[20];  /* 10^0 .. 10^19 */
void init_tables(void);

static inline int bitlen128(u128 x) {
    uint64_t hi = (uint64_t)(x >> 64), lo = (uint64_t)x;
    if (hi) return 128 - __builtin_clzll(hi);
    if (lo) return 64 - __builtin_clzll(lo);
    return 0;
}

#include "numparse.h"
#include "numformat.h"

#endif
