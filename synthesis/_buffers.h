/*
 * Buffer-protocol helpers shared by the C extensions of synthesis (no numpy headers needed):
 * acquire C-contiguous arrays of a given item type, check lengths and arguments, name the
 * offending argument in every error.
 */
#ifndef ABOCD_BUFFERS_H
#define ABOCD_BUFFERS_H

#define PY_SSIZE_T_CLEAN
#include <Python.h>

static inline int
format_is(const Py_buffer *b, char code)
{
    const char *f = b->format;
    if (f == NULL)
        return code == 'B';
    if (*f == '<' || *f == '=' || *f == '@')
        f++;
    return f[0] == code && f[1] == '\0';
}

/* Acquire a C-contiguous buffer of item type `code` ('d' float64, 'q'/'l' int64, '?'/'B' bytes). */
static inline int
acquire(PyObject *obj, Py_buffer *b, char code, int writable, const char *name)
{
    int flags = PyBUF_C_CONTIGUOUS | PyBUF_FORMAT | (writable ? PyBUF_WRITABLE : 0);
    if (PyObject_GetBuffer(obj, b, flags) < 0) {
        PyErr_Clear();
        PyErr_Format(PyExc_TypeError, "%s must be a %sC-contiguous array", name,
                     writable ? "writable " : "");
        return -1;
    }
    int ok;
    if (code == 'd')
        ok = b->itemsize == 8 && format_is(b, 'd');
    else if (code == 'q')
        ok = b->itemsize == 8 && (format_is(b, 'q') || format_is(b, 'l'));
    else
        ok = b->itemsize == 1 && (format_is(b, '?') || format_is(b, 'B'));
    if (!ok) {
        PyErr_Format(PyExc_TypeError, "%s has the wrong dtype (format %s)", name,
                     b->format ? b->format : "B");
        PyBuffer_Release(b);
        return -1;
    }
    return 0;
}

static inline void
release_all(Py_buffer *bufs, int n)
{
    for (int i = 0; i < n; i++)
        PyBuffer_Release(&bufs[i]);
}

/* Acquire nargs float64 buffers of one common length; the last `n_out` are written. */
static inline Py_ssize_t
acquire_same(PyObject *const *objs, Py_buffer *bufs, int nbuf, int n_out, const char *const *names)
{
    for (int i = 0; i < nbuf; i++) {
        if (acquire(objs[i], &bufs[i], 'd', i >= nbuf - n_out, names[i]) < 0) {
            release_all(bufs, i);
            return -1;
        }
    }
    Py_ssize_t len = bufs[0].len / 8;
    for (int i = 1; i < nbuf; i++) {
        if (bufs[i].len / 8 != len) {
            PyErr_Format(PyExc_ValueError, "%s has %zd items, %s has %zd", names[i],
                         bufs[i].len / 8, names[0], len);
            release_all(bufs, nbuf);
            return -1;
        }
    }
    return len;
}

static inline int
scalar_arg(PyObject *obj, double *out, const char *name)
{
    *out = PyFloat_AsDouble(obj);
    if (*out == -1.0 && PyErr_Occurred()) {
        PyErr_Format(PyExc_TypeError, "%s must be a number", name);
        return -1;
    }
    return 0;
}

#define CHECK_NARGS(fname, want)                                                             \
    if (nargs != (want)) {                                                                   \
        PyErr_Format(PyExc_TypeError, fname " takes %d arguments, got %zd", (want), nargs);  \
        return NULL;                                                                         \
    }

#endif /* ABOCD_BUFFERS_H */
