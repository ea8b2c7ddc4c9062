/*
 * rotcli.io._kernel -- the compiled path of the point-file engine.
 *
 *   parse(), assemble()   the two-step path (twostep.c)
 *   affine()              the one-pass path for affine maps (affine.c)
 *   count_lines()         newlines in a buffer (affine.c)
 *   format(), check_format()   the formatter alone, for tests and tests/bench
 *
 * Number text: numtext.h.  Built with -ffp-contract=off (no fused multiply-add).
 */

#include "kernel.h"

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
