/*
 * resection._p3p_c: CPython wrapper calling the generated C99 P3P solver on N problems.
 *
 * Hand-written; the solver itself is _generated/c/resection_p3p.c (compiled alongside by
 * setup.py, never copied). Buffers come through the buffer protocol (numpy arrays export
 * them), so no numpy C API is needed. The loop runs with the GIL released. Loaded by
 * resection.compiled, which refuses a build whose SOURCE_DIGEST is not the SHA-256 of the
 * generated source next to it (a stale build after regeneration).
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>

#include <string.h>

#include "resection_p3p.h"

#ifndef RESECTION_P3P_SOURCE_DIGEST
#error "setup.py passes -DRESECTION_P3P_SOURCE_DIGEST=<sha256 hex of resection_p3p.c>"
#endif
/* The batch entry point used: the AVX2 + FMA build of _p3p_avx2.c where GCC compiled it and
 * the CPU runs it (the same results bit for bit), else the portable one; chosen once, at
 * import (PyInit__p3p_c), and only read afterwards. */
typedef int (*rp3p_batch_fn)(long, const double (*)[3][2], const double (*)[3][3],
                             const double *, double (*)[4][3][3], double (*)[4][3],
                             double (*)[4][3], int *);
static rp3p_batch_fn batch_scales = resection_p3p_batch_scales;
static const char *vector_build = "portable";

#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__)
int resection_p3p_batch_scales_avx2(long n, const double (*image)[3][2],
                                    const double (*object)[3][3], const double *camera_constant,
                                    double (*rotation)[4][3][3], double (*centre)[4][3],
                                    double (*scales)[4][3], int *count);

static void choose_batch(void)
{
    __builtin_cpu_init();
    if (__builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma")) {
        batch_scales = resection_p3p_batch_scales_avx2;
        vector_build = "avx2+fma";
    }
}
#else
static void choose_batch(void) {}
#endif

/* The digest is passed unquoted (64 hex digits: a single pp-number or identifier token). */
#define RP3P_STRING(x) #x
#define RP3P_EXPAND_STRING(x) RP3P_STRING(x)

/* The buffer format is one native item of type `code` ('d' double, 'i' int): "d", "@d",
 * "=d" (standard size equals native for these on every platform CPython supports), or an
 * explicit byte order that is the native one. */
static int native_format(const char *format, char code)
{
    const union {
        unsigned short u;
        unsigned char c[2];
    } probe = {1};
    const char native_order = probe.c[0] ? '<' : '>';
    if (format == NULL) return code == 'B'; /* NULL means unsigned bytes */
    if (format[0] == '@' || format[0] == '=' || format[0] == native_order) ++format;
    return format[0] == code && format[1] == '\0';
}

/* Get a C-contiguous buffer of `ndim` dimensions: shape[0] = *n (or sets *n if *n < 0),
 * shape[1:] = tail. On failure sets TypeError (not a buffer, wrong item type) or ValueError
 * (shape, contiguity, read-only output) naming the argument, and returns -1. */
static int get_array(PyObject *obj, Py_buffer *view, const char *name, char code, int writable,
                     int ndim, const Py_ssize_t *tail, Py_ssize_t *n)
{
    const Py_ssize_t itemsize = code == 'd' ? (Py_ssize_t)sizeof(double) : (Py_ssize_t)sizeof(int);
    const char *type = code == 'd' ? "float64 ('d')" : "C int ('i', e.g. numpy.intc)";
    int k;
    if (PyObject_GetBuffer(obj, view, PyBUF_RECORDS_RO) < 0) {
        PyErr_Clear();
        PyErr_Format(PyExc_TypeError, "%s: expected an array of %s supporting the buffer protocol, "
                     "got %.100s", name, type, Py_TYPE(obj)->tp_name);
        return -1;
    }
    if (view->itemsize != itemsize || !native_format(view->format, code)) {
        PyErr_Format(PyExc_TypeError, "%s: expected items of %s, got format '%s'", name, type,
                     view->format ? view->format : "B");
        goto fail;
    }
    if (view->ndim != ndim) {
        PyErr_Format(PyExc_ValueError, "%s: expected %d dimensions, got %d", name, ndim,
                     view->ndim);
        goto fail;
    }
    if (*n < 0) *n = view->shape[0];
    if (view->shape[0] != *n) {
        PyErr_Format(PyExc_ValueError, "%s: expected %zd problems (first dimension), got %zd",
                     name, *n, view->shape[0]);
        goto fail;
    }
    for (k = 1; k < ndim; ++k)
        if (view->shape[k] != tail[k - 1]) {
            PyErr_Format(PyExc_ValueError, "%s: dimension %d must be %zd, got %zd", name, k,
                         tail[k - 1], view->shape[k]);
            goto fail;
        }
    if (!PyBuffer_IsContiguous(view, 'C')) {
        PyErr_Format(PyExc_ValueError, "%s: must be C-contiguous", name);
        goto fail;
    }
    if (writable && view->readonly) {
        PyErr_Format(PyExc_ValueError, "%s: output buffer is read-only", name);
        goto fail;
    }
    return 0;
fail:
    PyBuffer_Release(view);
    return -1;
}

PyDoc_STRVAR(solve_doc,
"solve(image, objects, camera_constant, rotation_out, centre_out, count_out,\n"
"      scales_out=None)\n"
"--\n\n"
"Run resection_p3p_batch_scales (scales only with scales_out) on N problems\n"
"(GIL released).\n\n"
"image (N,3,2) reduced image coordinates (principal point subtracted), objects (N,3,3),\n"
"camera_constant (N,): C-contiguous float64 buffers. Writes rotation_out (N,4,3,3),\n"
"centre_out (N,4,3) float64 and count_out (N,) C int: problem i has count_out[i]\n"
"solutions in slots 0..count-1 by increasing lambda_1; the other slots are zeroed.\n"
"scales_out (N,4,3) float64, if given, receives the scale factors lambda_i of eq. 1\n"
"for the image vectors (x_i, y_i, -z) (zero in empty slots).\n"
"Raises TypeError (not a buffer, wrong item type) or ValueError (shape, contiguity,\n"
"read-only output) naming the argument.");

static PyObject *solve(PyObject *self, PyObject *args)
{
    static const char *names[7] = {"image",     "objects",   "camera_constant", "rotation_out",
                                   "centre_out", "count_out", "scales_out"};
    static const char codes[7] = {'d', 'd', 'd', 'd', 'd', 'i', 'd'};
    static const int ndims[7] = {3, 3, 1, 4, 3, 1, 3};
    static const Py_ssize_t tails[7][3] = {{3, 2, 0}, {3, 3, 0}, {0, 0, 0}, {4, 3, 3},
                                           {4, 3, 0}, {0, 0, 0}, {4, 3, 0}};
    PyObject *obj[7] = {NULL, NULL, NULL, NULL, NULL, NULL, Py_None};
    Py_buffer view[7];
    Py_ssize_t n = -1, i;
    int k, got = 0, want;
    (void)self;
    if (!PyArg_UnpackTuple(args, "solve", 6, 7, &obj[0], &obj[1], &obj[2], &obj[3], &obj[4],
                           &obj[5], &obj[6]))
        return NULL;
    want = obj[6] == Py_None ? 6 : 7;
    for (k = 0; k < want; ++k, ++got)
        if (get_array(obj[k], &view[k], names[k], codes[k], k >= 3, ndims[k], tails[k], &n) < 0)
            break;
    if (got == want) {
        const double *image = (const double *)view[0].buf;
        const double *objects = (const double *)view[1].buf;
        const double *z = (const double *)view[2].buf;
        double *rotation = (double *)view[3].buf;
        double *centre = (double *)view[4].buf;
        int *count = (int *)view[5].buf;
        double *scales = want == 7 ? (double *)view[6].buf : NULL;
        Py_BEGIN_ALLOW_THREADS
        /* the batch entry point: the same solutions as resection_p3p(_scales) per problem */
        batch_scales((long)n, (const double(*)[3][2])image, (const double(*)[3][3])objects, z,
                     (double(*)[4][3][3])rotation, (double(*)[4][3])centre,
                     (double(*)[4][3])scales, count);
        for (i = 0; i < n; ++i) {
            double(*rot)[3][3] = (double(*)[3][3])(rotation + 36 * i);
            double(*cen)[3] = (double(*)[3])(centre + 12 * i);
            double(*lam)[3] = scales != NULL ? (double(*)[3])(scales + 12 * i) : NULL;
            int m = count[i];
            if (m < 0 || m > 4) m = 0; /* (the API promises 0..4) */
            /* the solver writes only slots < m: the rest is zeroed, as in the numpy batch */
            memset(rot[m], 0, sizeof(double) * 9 * (size_t)(4 - m));
            memset(cen[m], 0, sizeof(double) * 3 * (size_t)(4 - m));
            if (lam != NULL) memset(lam[m], 0, sizeof(double) * 3 * (size_t)(4 - m));
            count[i] = m;
        }
        Py_END_ALLOW_THREADS
    }
    for (k = 0; k < got; ++k) PyBuffer_Release(&view[k]);
    if (got < want) return NULL;
    Py_RETURN_NONE;
}

static PyMethodDef methods[] = {
    {"solve", solve, METH_VARARGS, solve_doc},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module = {
    PyModuleDef_HEAD_INIT,
    "resection._p3p_c",
    "The generated C99 P3P solver (resection_p3p.c) for N problems; see resection.compiled.",
    -1,
    methods,
    NULL,
    NULL,
    NULL,
    NULL,
};

PyMODINIT_FUNC PyInit__p3p_c(void)
{
    PyObject *m = PyModule_Create(&module);
    if (m == NULL) return NULL;
    choose_batch();
    /* which build of the solver the batch runs: "avx2+fma" or "portable" */
    if (PyModule_AddStringConstant(m, "VECTOR_BUILD", vector_build) < 0) {
        Py_DECREF(m);
        return NULL;
    }
    /* SHA-256 (hex) of the generated resection_p3p.c this module was compiled from */
    if (PyModule_AddStringConstant(m, "SOURCE_DIGEST",
                                   RP3P_EXPAND_STRING(RESECTION_P3P_SOURCE_DIGEST)) < 0) {
        Py_DECREF(m);
        return NULL;
    }
    return m;
}
