/*
 * Compiled inner loops of the grid abstraction (module synthesis.abstraction._kernels).
 *
 * Each function does, in one pass, what synthesis/integrate.py and synthesis/abstraction.py
 * otherwise do with several numpy operations, with the same IEEE operations in the same order:
 * the results are identical bit for bit (the build turns floating-point contraction off, so no
 * fused multiply-add changes a rounding). The Python side checks shapes; these functions check
 * that every buffer is a C-contiguous float64 (or int64 / uint8) array of the expected length.
 */
#include "_buffers.h"

#include <math.h>
#include <stdint.h>
#include <string.h>

static void
loop_first(Py_ssize_t n, const double *k0, double c, const double *x, double *tmp)
{
    for (Py_ssize_t i = 0; i < n; i++)
        tmp[i] = k0[i] * c + x[i];
}

static void
loop_second(Py_ssize_t n, const double *k0, const double *k1, double c, const double *x,
            double *acc, double *tmp)
{
    for (Py_ssize_t i = 0; i < n; i++) {
        double a = k1[i];
        acc[i] = a * 2.0 + k0[i];
        tmp[i] = a * c + x[i];
    }
}

static void
loop_third(Py_ssize_t n, const double *k2, double c, const double *x, double *acc, double *tmp)
{
    for (Py_ssize_t i = 0; i < n; i++) {
        double a = k2[i];
        acc[i] += a * 2.0;
        tmp[i] = a * c + x[i];
    }
}

static void
loop_last(Py_ssize_t n, const double *k3, double h6, const double *acc, double *x)
{
    for (Py_ssize_t i = 0; i < n; i++)
        x[i] += (acc[i] + k3[i]) * h6;
}

/* rk4_first(k0, c, x, tmp): tmp = k0 * c + x */
static PyObject *
rk4_first(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    CHECK_NARGS("rk4_first", 4);
    double c;
    if (scalar_arg(args[1], &c, "c") < 0)
        return NULL;
    PyObject *objs[3] = {args[0], args[2], args[3]};
    static const char *const names[3] = {"k0", "x", "tmp"};
    Py_buffer b[3];
    Py_ssize_t n = acquire_same(objs, b, 3, 1, names);
    if (n < 0)
        return NULL;
    const double *k0 = b[0].buf, *x = b[1].buf;
    double *tmp = b[2].buf;
    Py_BEGIN_ALLOW_THREADS
    loop_first(n, k0, c, x, tmp);
    Py_END_ALLOW_THREADS
    release_all(b, 3);
    Py_RETURN_NONE;
}

/* rk4_second(k0, k1, c, x, acc, tmp): acc = k1 * 2 + k0; tmp = k1 * c + x */
static PyObject *
rk4_second(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    CHECK_NARGS("rk4_second", 6);
    double c;
    if (scalar_arg(args[2], &c, "c") < 0)
        return NULL;
    PyObject *objs[5] = {args[0], args[1], args[3], args[4], args[5]};
    static const char *const names[5] = {"k0", "k1", "x", "acc", "tmp"};
    Py_buffer b[5];
    Py_ssize_t n = acquire_same(objs, b, 5, 2, names);
    if (n < 0)
        return NULL;
    const double *k0 = b[0].buf, *k1 = b[1].buf, *x = b[2].buf;
    double *acc = b[3].buf, *tmp = b[4].buf;
    Py_BEGIN_ALLOW_THREADS
    loop_second(n, k0, k1, c, x, acc, tmp);
    Py_END_ALLOW_THREADS
    release_all(b, 5);
    Py_RETURN_NONE;
}

/* rk4_third(k2, c, x, acc, tmp): acc += k2 * 2; tmp = k2 * c + x */
static PyObject *
rk4_third(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    CHECK_NARGS("rk4_third", 5);
    double c;
    if (scalar_arg(args[1], &c, "c") < 0)
        return NULL;
    PyObject *objs[4] = {args[0], args[2], args[3], args[4]};
    static const char *const names[4] = {"k2", "x", "acc", "tmp"};
    Py_buffer b[4];
    Py_ssize_t n = acquire_same(objs, b, 4, 2, names);
    if (n < 0)
        return NULL;
    const double *k2 = b[0].buf, *x = b[1].buf;
    double *acc = b[2].buf, *tmp = b[3].buf;
    Py_BEGIN_ALLOW_THREADS
    loop_third(n, k2, c, x, acc, tmp);
    Py_END_ALLOW_THREADS
    release_all(b, 4);
    Py_RETURN_NONE;
}

/* rk4_last(k3, h6, acc, x): x += (acc + k3) * h6 */
static PyObject *
rk4_last(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    CHECK_NARGS("rk4_last", 4);
    double h6;
    if (scalar_arg(args[1], &h6, "h6") < 0)
        return NULL;
    PyObject *objs[3] = {args[0], args[2], args[3]};
    static const char *const names[3] = {"k3", "acc", "x"};
    Py_buffer b[3];
    Py_ssize_t n = acquire_same(objs, b, 3, 1, names);
    if (n < 0)
        return NULL;
    const double *k3 = b[0].buf, *acc = b[1].buf;
    double *x = b[2].buf;
    Py_BEGIN_ALLOW_THREADS
    loop_last(n, k3, h6, acc, x);
    Py_END_ALLOW_THREADS
    release_all(b, 3);
    Py_RETURN_NONE;
}

/* Values of a floor beyond this are treated as an unbounded box (a full wrap). */
#define BOX_LIMIT 4503599627370496.0 /* 2^52 */

/*
 * boxes(xp, rp, params, ok, lo, ext)
 *   xp, rp: (dim, N) float64, post centres and radii
 *   params: (8, dim) float64 rows z, first, half (eta / 2), eta, dom_lo, dom_hi, periodic, n
 *   ok: (N,) bool out; lo, ext: (dim, N) int64 out (rows with ok false hold zeros)
 * SCOTS's box arithmetic, as synthesis.abstraction.boxes.boxes_numpy. Returns the number of rows in
 * domain whose box is empty in some dimension (right < left: a negative radius).
 */
static PyObject *
boxes(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    CHECK_NARGS("boxes", 6);
    Py_buffer b[6];
    static const char *const names[6] = {"xp", "rp", "params", "ok", "lo", "ext"};
    static const char codes[6] = {'d', 'd', 'd', '?', 'q', 'q'};
    for (int i = 0; i < 6; i++) {
        if (acquire(args[i], &b[i], codes[i], i >= 3, names[i]) < 0) {
            release_all(b, i);
            return NULL;
        }
    }
    Py_ssize_t rows = b[3].len;
    Py_ssize_t dim = rows > 0 ? (b[0].len / 8) / rows : 0;
    if (rows == 0) {
        release_all(b, 6);
        return PyLong_FromLong(0);
    }
    if (b[0].len / 8 != dim * rows || b[1].len / 8 != dim * rows || b[2].len / 8 != 8 * dim ||
        b[4].len / 8 != dim * rows || b[5].len / 8 != dim * rows) {
        PyErr_SetString(PyExc_ValueError, "boxes: inconsistent array sizes");
        release_all(b, 6);
        return NULL;
    }
    const double *xp = b[0].buf, *rp = b[1].buf, *prm = b[2].buf;
    uint8_t *ok = b[3].buf;
    int64_t *lo = b[4].buf, *ext = b[5].buf;
    Py_ssize_t empty = 0;
    Py_BEGIN_ALLOW_THREADS
    memset(ok, 1, (size_t)rows);
    for (Py_ssize_t d = 0; d < dim; d++) {
        const double z = prm[d], first = prm[dim + d], half = prm[2 * dim + d];
        const double eta = prm[3 * dim + d], dlo = prm[4 * dim + d], dhi = prm[5 * dim + d];
        const int periodic = prm[6 * dim + d] != 0.0;
        const int64_t nd = (int64_t)prm[7 * dim + d];
        const double *x = xp + d * rows, *r = rp + d * rows;
        int64_t *l = lo + d * rows, *e = ext + d * rows;
        for (Py_ssize_t j = 0; j < rows; j++) {
            double left = x[j] - r[j];
            left -= z;
            double right = x[j] + r[j];
            right += z;
            int good;
            if (periodic)
                good = isfinite(left) && isfinite(right);
            else
                good = left > dlo && right < dhi;
            ok[j] = ok[j] && good;
            if (!ok[j]) {
                l[j] = 0;
                e[j] = 0;
                continue;
            }
            double fl = floor((left - first + half) / eta);
            double fr = floor((right - first + half) / eta);
            if (periodic) {
                if (fl < -BOX_LIMIT || fr > BOX_LIMIT) {
                    l[j] = 0;
                    e[j] = nd;
                    continue;
                }
                int64_t a = (int64_t)fl, w = (int64_t)fr - a + 1;
                if (w >= nd) {
                    l[j] = 0;
                    e[j] = nd;
                } else {
                    a %= nd;
                    l[j] = a < 0 ? a + nd : a;
                    e[j] = w;
                }
            } else {
                int64_t a = (int64_t)fl;
                l[j] = a;
                e[j] = (int64_t)fr - a + 1;
            }
        }
    }
    /* a row that failed in a later dimension: clear the earlier ones too */
    for (Py_ssize_t j = 0; j < rows; j++) {
        if (!ok[j]) {
            for (Py_ssize_t d = 0; d < dim; d++) {
                lo[d * rows + j] = 0;
                ext[d * rows + j] = 0;
            }
        } else {
            for (Py_ssize_t d = 0; d < dim; d++) {
                if (ext[d * rows + j] < 1) {
                    empty++;
                    break;
                }
            }
        }
    }
    Py_END_ALLOW_THREADS
    release_all(b, 6);
    return PyLong_FromSsize_t(empty);
}

static PyMethodDef methods[] = {
    {"rk4_first", (PyCFunction)(void (*)(void))rk4_first, METH_FASTCALL,
     "rk4_first(k0, c, x, tmp): tmp = k0 * c + x"},
    {"rk4_second", (PyCFunction)(void (*)(void))rk4_second, METH_FASTCALL,
     "rk4_second(k0, k1, c, x, acc, tmp): acc = k1 * 2 + k0; tmp = k1 * c + x"},
    {"rk4_third", (PyCFunction)(void (*)(void))rk4_third, METH_FASTCALL,
     "rk4_third(k2, c, x, acc, tmp): acc += k2 * 2; tmp = k2 * c + x"},
    {"rk4_last", (PyCFunction)(void (*)(void))rk4_last, METH_FASTCALL,
     "rk4_last(k3, h6, acc, x): x += (acc + k3) * h6"},
    {"boxes", (PyCFunction)(void (*)(void))boxes, METH_FASTCALL,
     "boxes(xp, rp, params, ok, lo, ext) -> number of empty boxes: SCOTS's box arithmetic"},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module = {
    PyModuleDef_HEAD_INIT, "_kernels",
    "Compiled inner loops of the grid abstraction (RK4 stages, box arithmetic).",
    -1, methods, NULL, NULL, NULL, NULL,
};

PyMODINIT_FUNC
PyInit__kernels(void)
{
    return PyModule_Create(&module);
}
