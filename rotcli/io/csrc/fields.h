/*
 * How every compiled path splits a data line into fields: the spans the edit
 * plan's cuts refer to, and the row-length rule of the layout.
 *
 *   delim >= 0   fields separated by that byte; each field's value span is
 *                its raw span without the spaces and tabs around it
 *   delim < 0    fields are runs of bytes other than space and tab
 */

#ifndef ROTCLI_FIELDS_H
#define ROTCLI_FIELDS_H

#include "numtext.h"

typedef struct {
    const char *buf;
    int delim, need, max_fields;   /* max_fields -1: no limit */
    char dsep;                     /* decimal separator */
    int64_t *f;                    /* 4 cuts per field 0..need */
    const uint8_t *isc;            /* NULL, or per field: parse it while splitting */
    uint8_t *got;                  /* per field: it was parsed (when isc) */
    double *fv;                    /* per field: its value, when got */
} Fields;

/* Field spans of the line [ls, le) into job->f (raw start, raw end, value
 * start, value end per field 0..need); the fields marked in job->isc (when
 * not NULL) that are plain numbers are parsed on the way (job->fv, job->got),
 * the others are left to parse_number.  0 when a field is missing or the line
 * has more fields than max_fields (the reference path then says which). */
static inline int split_fields(Fields *job, Py_ssize_t ls, Py_ssize_t le) {
    const char *buf = job->buf;
    int64_t *f = job->f;
    const uint8_t *isc = job->isc;
    uint8_t *got = job->got;   /* locals: stores through uint8_t may alias *job */
    double *fv = job->fv;
    const int need = job->need, delim = job->delim, max_fields = job->max_fields;
    const char dsep = job->dsep;
    int j = 0;
    Py_ssize_t rest = -1;   /* where the fields after `need` begin; -1: there are none */
    if (delim < 0) {
        Py_ssize_t p = ls;
        while (j <= need) {
            while (p < le && (buf[p] == ' ' || buf[p] == '\t')) p++;
            if (p >= le) break;
            Py_ssize_t s = p;
            int got_j = isc && isc[j] && plain_number(buf, s, le, ' ', '\t', dsep, &p, &fv[j]);
            if (isc) got[j] = (uint8_t)got_j;
            if (!got_j)
                while (p < le && buf[p] != ' ' && buf[p] != '\t') p++;
            f[4 * j] = f[4 * j + 2] = s;
            f[4 * j + 1] = f[4 * j + 3] = p;
            j++;
        }
        rest = p;
    } else {
        const char dl = (char)delim;
        Py_ssize_t p = ls;
        while (j <= need) {
            Py_ssize_t s = p, e = p;
            if (isc && isc[j] && plain_number(buf, s, le, dl, dl, dsep, &e, &fv[j])) {
                got[j] = 1;
                f[4 * j] = f[4 * j + 2] = s;
                f[4 * j + 1] = f[4 * j + 3] = e;
            } else {
                if (isc) got[j] = 0;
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
    if (max_fields >= 0 && rest >= 0) {   /* count the fields after `need` */
        int nf = j;
        if (delim < 0) {
            for (Py_ssize_t p = rest; p < le; p++)
                if (buf[p] != ' ' && buf[p] != '\t' && (buf[p - 1] == ' ' || buf[p - 1] == '\t'))
                    nf++;
        } else {
            nf++;
            for (Py_ssize_t p = rest; p < le; p++) nf += buf[p] == (char)delim;
        }
        if (nf > max_fields) return 0;
    }
    return j <= max_fields || max_fields < 0;
}

#endif
