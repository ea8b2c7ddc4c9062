/* The kernel's tables of powers of ten (see numtext.h). */

#include "numtext.h"

u128 P10[39];      /* 10^0 .. 10^38 as 128-bit integers */
double D10[23];    /* 10^0 .. 10^22, exact doubles */
uint64_t U10[20];  /* 10^0 .. 10^19 */

void init_tables(void) {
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
