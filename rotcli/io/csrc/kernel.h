/* The functions of rotcli.io._kernel, one module made of several files. */

#ifndef ROTCLI_KERNEL_H
#define ROTCLI_KERNEL_H

#include "numtext.h"

PyObject *k_parse(PyObject *self, PyObject *args);        /* twostep.c */
PyObject *k_assemble(PyObject *self, PyObject *args);     /* twostep.c */
PyObject *k_affine(PyObject *self, PyObject *args);       /* affine.c */
PyObject *k_count_lines(PyObject *self, PyObject *args);  /* affine.c */

#endif
