/*
 * The SCOTS vehicle benchmark's right-hand side, arithmetic part (module
 * synthesis.examples._scots_vehicle): what a user of rk4_post would compile, as SCOTS users compile
 * their C++ lambdas. The tangent itself stays numpy's vectorised np.tan (see
 * synthesis/scots_vehicle.py, rhs_compiled); these two loops do the arithmetic around it with
 * the same IEEE operations, in the same order, as rhs_numpy, so the results are identical.
 */
#include "_buffers.h"

static void
loop_half_angle(Py_ssize_t n, const double *th, const double *ha, double *t)
{
    for (Py_ssize_t j = 0; j < n; j++)
        t[j] = th[j] * 0.5 + ha[j];
}

static void
loop_bicycle(Py_ssize_t n, const double *t, const double *g, const double *g2, const double *w,
             double *o0, double *o1, double *o2)
{
    for (Py_ssize_t j = 0; j < n; j++) {
        double tj = t[j];
        double q = g2[j] / (tj * tj + 1.0);
        o0[j] = q - g[j];
        o1[j] = q * tj;
        o2[j] = w[j];
    }
}

/* half_angle(theta, half_alpha, t): t = theta * 0.5 + half_alpha */
static PyObject *
half_angle(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    CHECK_NARGS("half_angle", 3);
    static const char *const names[3] = {"theta", "half_alpha", "t"};
    Py_buffer b[3];
    Py_ssize_t n = acquire_same(args, b, 3, 1, names);
    if (n < 0)
        return NULL;
    const double *th = b[0].buf, *ha = b[1].buf;
    double *t = b[2].buf;
    loop_half_angle(n, th, ha, t);
    release_all(b, 3);
    Py_RETURN_NONE;
}

/* bicycle_from_tan(t, g, g2, w, out0, out1, out2):
 * q = g2 / (t * t + 1); out0 = q - g; out1 = q * t; out2 = w */
static PyObject *
bicycle_from_tan(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    CHECK_NARGS("bicycle_from_tan", 7);
    static const char *const names[7] = {"t", "g", "g2", "w", "out0", "out1", "out2"};
    Py_buffer b[7];
    Py_ssize_t n = acquire_same(args, b, 7, 3, names);
    if (n < 0)
        return NULL;
    const double *t = b[0].buf, *g = b[1].buf, *g2 = b[2].buf, *w = b[3].buf;
    double *o0 = b[4].buf, *o1 = b[5].buf, *o2 = b[6].buf;
    loop_bicycle(n, t, g, g2, w, o0, o1, o2);
    release_all(b, 7);
    Py_RETURN_NONE;
}

static PyMethodDef methods[] = {
    {"half_angle", (PyCFunction)(void (*)(void))half_angle, METH_FASTCALL,
     "half_angle(theta, half_alpha, t): t = theta * 0.5 + half_alpha"},
    {"bicycle_from_tan", (PyCFunction)(void (*)(void))bicycle_from_tan, METH_FASTCALL,
     "bicycle_from_tan(t, g, g2, w, out0, out1, out2): the vehicle's rhs from t = tan(s / 2)"},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module = {
    PyModuleDef_HEAD_INIT, "_scots_vehicle",
    "The SCOTS vehicle benchmark's right-hand side arithmetic, compiled.",
    -1, methods, NULL, NULL, NULL, NULL,
};

PyMODINIT_FUNC
PyInit__scots_vehicle(void)
{
    return PyModule_Create(&module);
}
