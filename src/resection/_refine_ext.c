/*
 * resection._refine_c: the Gauss-Newton refinement of resection.resect and the statistics of
 * its result, in C (the numpy functions resect.refine and classical.precision are the
 * reference and the fallback).
 *
 * Hand-written driver (normal equations, 6x6 solve, step control, convergence test) around
 * the generated kernels of _generated/c/resection_collinearity.h (the collinearity equations
 * with their design matrix, and R_X(omega) R_Y(phi) R_Z(kappa)). Buffers come through the
 * buffer protocol; resection.compiled_refine passes C-contiguous float64 arrays and checks
 * their shapes, this module checks their byte sizes. Loaded by resection.compiled_refine,
 * which refuses a build whose SOURCE_DIGEST is not the SHA-256 of the generated header next
 * to it (a stale build after regeneration).
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>

#include <math.h>
#include <string.h>

#include "resection_collinearity.h"

#ifndef RESECTION_REFINE_SOURCE_DIGEST
#error "setup.py passes -DRESECTION_REFINE_SOURCE_DIGEST=<sha256 hex of the header>"
#endif
#define RREF_STRING(x) #x
#define RREF_EXPAND_STRING(x) RREF_STRING(x)

/* Outcomes of refine (returned to Python). */
#define RREF_NOT_CONVERGED 0
#define RREF_CONVERGED 1
#define RREF_FALLBACK -1 /* the normal equations need the SVD route: numpy takes over */

#define RREF_J(name) RP3P_COLLINEARITY_OUT_##name

/* u = R^T (X - c) of every point, as numpy's (objects - centre) @ rotation. */
static void camera_frame(const double x[3], const double r[9], const double c[3], double u[3])
{
    const double d0 = x[0] - c[0], d1 = x[1] - c[1], d2 = x[2] - c[2];
    int j;
    for (j = 0; j < 3; ++j) u[j] = d0 * r[j] + d1 * r[3 + j] + d2 * r[6 + j];
}

/* Residuals (n, 2) of eq. 1 at (R, c) and their sum of squares, as resect._fit: where a
 * point has lambda <= 0 (or NaN) the cost is INFINITY and the residuals are image - u[:2]. */
static double fit(Py_ssize_t n, const double *image, const double *objects, double z,
                  const double r[9], const double c[3], double *res)
{
    double cost = 0.0, u[3], lam;
    int behind = 0;
    Py_ssize_t i;
    for (i = 0; i < n; ++i) {
        camera_frame(objects + 3 * i, r, c, u);
        lam = -u[2] / z;
        if (!(lam > 0)) behind = 1;
        res[2 * i] = image[2 * i] - u[0] / lam;
        res[2 * i + 1] = image[2 * i + 1] - u[1] / lam;
        cost += res[2 * i] * res[2 * i] + res[2 * i + 1] * res[2 * i + 1];
    }
    if (!behind) return cost;
    for (i = 0; i < n; ++i) {
        camera_frame(objects + 3 * i, r, c, u);
        res[2 * i] = image[2 * i] - u[0];
        res[2 * i + 1] = image[2 * i + 1] - u[1];
    }
    return INFINITY;
}

/* Add one design-matrix row a (6) with right-hand side l to N = A^T A (upper) and g = A^T l. */
static void accumulate(const double a[6], double l, double nm[36], double g[6])
{
    int j, k;
    for (j = 0; j < 6; ++j) {
        g[j] += a[j] * l;
        for (k = j; k < 6; ++k) nm[6 * j + k] += a[j] * a[k];
    }
}

/* N and g of the local parametrisation at (R, c): the generated kernel at delta = 0 in the
 * camera frame, its centre columns mapped to object space (resect._local_design_matrix).
 * Returns 0 when J or the residuals are not all finite. (Sums in local arrays: no aliasing
 * with the outputs, so they stay in registers.) */
static int local_normal(Py_ssize_t n, const double *objects, double z, const double r[9],
                        const double c[3], const double *res, double nm[36], double g[6])
{
    double in[RP3P_COLLINEARITY_IN_SIZE] = {0}, out[RP3P_COLLINEARITY_OUT_SIZE], a[6];
    double sn[36] = {0}, sg[6] = {0}, rt[9];
    const int first[2] = {RREF_J(dx_dX0), RREF_J(dy_dX0)};
    int finite = 1, row, j;
    Py_ssize_t i;
    memcpy(rt, r, sizeof rt);
    in[RP3P_COLLINEARITY_IN_z] = z;
    in[RP3P_COLLINEARITY_IN_co] = in[RP3P_COLLINEARITY_IN_cp] = in[RP3P_COLLINEARITY_IN_ck] = 1.0;
    for (i = 0; i < n; ++i) {
        camera_frame(objects + 3 * i, rt, c, in + RP3P_COLLINEARITY_IN_dX);
        collinearity(in, out);
        for (row = 0; row < 2; ++row) {
            const double *o = out + first[row];
            for (j = 0; j < 3; ++j)
                a[j] = o[0] * rt[3 * j] + o[1] * rt[3 * j + 1] + o[2] * rt[3 * j + 2];
            for (j = 3; j < 6; ++j) a[j] = o[j];
            for (j = 0; j < 6; ++j) finite &= isfinite(a[j]) != 0;
            finite &= isfinite(res[2 * i + row]) != 0;
            accumulate(a, res[2 * i + row], sn, sg);
        }
    }
    memcpy(nm, sn, sizeof sn);
    memcpy(g, sg, sizeof sg);
    return finite;
}

/* Solve N s = g for the 6x6 symmetric N (upper triangle given), equilibrated by the column
 * norms sqrt(diag N), by Gaussian elimination with partial pivoting (as LAPACK's gesv that
 * numpy.linalg.solve calls). Returns 0 where resect._step takes the SVD route: N not finite,
 * a diagonal entry <= 1e-280, or an exactly zero pivot. */
static int normal_step(double nm[36], const double g[6], double step[6])
{
    double a[6][7], norms[6], t;
    int j, k, p, q;
    for (j = 0; j < 6; ++j)
        for (k = 0; k < j; ++k) nm[6 * j + k] = nm[6 * k + j];
    for (j = 0; j < 36; ++j)
        if (!isfinite(nm[j])) return 0;
    for (j = 0; j < 6; ++j) {
        if (!(nm[7 * j] > 1e-280)) return 0;
        norms[j] = sqrt(nm[7 * j]);
    }
    for (j = 0; j < 6; ++j) {
        for (k = 0; k < 6; ++k) a[j][k] = nm[6 * j + k] / (norms[j] * norms[k]);
        a[j][6] = g[j] / norms[j];
    }
    for (k = 0; k < 6; ++k) {
        p = k;
        for (j = k + 1; j < 6; ++j)
            if (fabs(a[j][k]) > fabs(a[p][k])) p = j;
        if (a[p][k] == 0.0) return 0;
        if (p != k)
            for (q = k; q < 7; ++q) t = a[k][q], a[k][q] = a[p][q], a[p][q] = t;
        for (j = k + 1; j < 6; ++j) {
            const double f = a[j][k] / a[k][k];
            for (q = k; q < 7; ++q) a[j][q] -= f * a[k][q];
        }
    }
    for (k = 5; k >= 0; --k) {
        t = a[k][6];
        for (q = k + 1; q < 6; ++q) t -= a[k][q] * step[q];
        step[k] = t / a[k][k];
    }
    for (j = 0; j < 6; ++j) step[j] /= norms[j];
    return 1;
}

/* R_new = R R_X(w) R_Y(p) R_Z(k) (generated opk_rotation), c_new = c + dc. */
static void update(const double r[9], const double c[3], const double step[6], double nr[9],
                   double nc[3])
{
    double in[RP3P_OPK_ROTATION_IN_SIZE], d[RP3P_OPK_ROTATION_OUT_SIZE];
    int i, j;
    in[RP3P_OPK_ROTATION_IN_co] = cos(step[3]);
    in[RP3P_OPK_ROTATION_IN_cp] = cos(step[4]);
    in[RP3P_OPK_ROTATION_IN_ck] = cos(step[5]);
    in[RP3P_OPK_ROTATION_IN_so] = sin(step[3]);
    in[RP3P_OPK_ROTATION_IN_sp] = sin(step[4]);
    in[RP3P_OPK_ROTATION_IN_sk] = sin(step[5]);
    opk_rotation(in, d);
    for (i = 0; i < 3; ++i)
        for (j = 0; j < 3; ++j)
            nr[3 * i + j] = r[3 * i] * d[RP3P_OPK_ROTATION_OUT_ROT + j] +
                            r[3 * i + 1] * d[RP3P_OPK_ROTATION_OUT_ROT + 3 + j] +
                            r[3 * i + 2] * d[RP3P_OPK_ROTATION_OUT_ROT + 6 + j];
    for (i = 0; i < 3; ++i) nc[i] = c[i] + step[i];
}

typedef struct {
    Py_ssize_t n;
    const double *image, *objects;
    double z, spread, angle_tol, centre_tol;
    int max_iterations, halvings;
} Problem;

/* Gauss-Newton with step halving, the rule of resect.refine; r, c updated in place, work
 * holds 4n doubles. Returns the outcome, *iterations the steps taken. */
static int gauss_newton(const Problem *pb, double r[9], double c[3], double *work,
                        int *iterations)
{
    double *res = work, *new_res = work + 2 * pb->n, *swap;
    double nm[36], g[6], step[6], nr[9], nc[3], cost, new_cost = INFINITY;
    int it, h, j, small, accepted = 0;
    cost = fit(pb->n, pb->image, pb->objects, pb->z, r, c, res);
    for (it = 1; it <= pb->max_iterations; ++it) {
        *iterations = it - 1;
        if (!local_normal(pb->n, pb->objects, pb->z, r, c, res, nm, g)) return RREF_NOT_CONVERGED;
        if (!normal_step(nm, g, step)) return RREF_FALLBACK;
        for (j = 0; j < 6; ++j)
            if (!isfinite(step[j])) return RREF_NOT_CONVERGED;
        small = fmax(fmax(fabs(step[3]), fabs(step[4])), fabs(step[5])) <= pb->angle_tol &&
                sqrt(step[0] * step[0] + step[1] * step[1] + step[2] * step[2]) <=
                    pb->centre_tol * pb->spread;
        for (h = 0; h <= pb->halvings; ++h) {
            update(r, c, step, nr, nc);
            new_cost = fit(pb->n, pb->image, pb->objects, pb->z, nr, nc, new_res);
            accepted = new_cost <= cost || (small && new_cost < INFINITY);
            if (accepted) break;
            for (j = 0; j < 6; ++j) step[j] /= 2;
        }
        if (!accepted) return RREF_CONVERGED; /* no step lowers the cost: at the minimum */
        memcpy(r, nr, sizeof nr);
        memcpy(c, nc, sizeof nc);
        swap = res, res = new_res, new_res = swap;
        cost = new_cost;
        *iterations = it;
        if (small) return RREF_CONVERGED;
    }
    *iterations = pb->max_iterations;
    return RREF_NOT_CONVERGED;
}

/* a * b * c (a buffer's size in bytes from the caller's counts), or -1 where a count is
 * negative or the product exceeds PY_SSIZE_T_MAX: get_buffer refuses it then, before any
 * multiplication can wrap around to a size that some buffer has. */
static Py_ssize_t product(Py_ssize_t a, Py_ssize_t b, Py_ssize_t c)
{
    if (a < 0 || b < 0 || c < 0) return -1;
    if (b != 0 && a > PY_SSIZE_T_MAX / b) return -1;
    a *= b;
    if (c != 0 && a > PY_SSIZE_T_MAX / c) return -1;
    return a * c;
}

/* A C-contiguous buffer of exactly `size` bytes (ValueError naming the argument otherwise;
 * a negative size: the counts that gave it are out of range). */
static int get_buffer(PyObject *obj, Py_buffer *view, const char *name, Py_ssize_t size,
                      int writable)
{
    if (size < 0) {
        PyErr_Format(PyExc_ValueError,
                     "%s: the counts given are negative or too large for any buffer", name);
        return -1;
    }
    if (PyObject_GetBuffer(obj, view, writable ? PyBUF_WRITABLE | PyBUF_ND : PyBUF_ND) < 0)
        return -1;
    if (view->len != size || !PyBuffer_IsContiguous(view, 'C')) {
        PyErr_Format(PyExc_ValueError, "%s: expected a C-contiguous buffer of %zd bytes", name,
                     size);
        PyBuffer_Release(view);
        return -1;
    }
    return 0;
}

/* Get buffers obj[0..count-1] of sizes[k] bytes, writable from index `first_out` on. */
static int get_buffers(PyObject **obj, Py_buffer *view, const char **names,
                       const Py_ssize_t *sizes, int count, int first_out)
{
    int k, j;
    for (k = 0; k < count; ++k)
        if (get_buffer(obj[k], &view[k], names[k], sizes[k], k >= first_out) < 0) {
            for (j = 0; j < k; ++j) PyBuffer_Release(&view[j]);
            return -1;
        }
    return 0;
}

PyDoc_STRVAR(refine_doc,
"refine(image, objects, z, rotation, centre, work, n, max_iterations, spread,\n"
"       angle_tolerance, centre_tolerance, halvings) -> (outcome, iterations)\n"
"--\n\n"
"Gauss-Newton on the collinearity equations of n points (resect.refine's rule).\n\n"
"image (n,2), objects (n,3) float64; rotation (3,3) and centre (3,) float64, updated in\n"
"place; work: 4n float64 scratch. outcome 1 converged, 0 not converged, -1 the normal\n"
"equations need the SVD route (the caller runs the numpy refinement instead).");

static PyObject *refine(PyObject *self, PyObject *args)
{
    static const char *names[5] = {"image", "objects", "rotation", "centre", "work"};
    PyObject *obj[5];
    Py_buffer view[5];
    Py_ssize_t n, sizes[5];
    Problem pb;
    int outcome, iterations = 0, k;
    (void)self;
    if (!PyArg_ParseTuple(args, "OOdOOOnidddi", &obj[0], &obj[1], &pb.z, &obj[2], &obj[3],
                          &obj[4], &n, &pb.max_iterations, &pb.spread, &pb.angle_tol,
                          &pb.centre_tol, &pb.halvings))
        return NULL;
    sizes[0] = product(16, n, 1);
    sizes[1] = product(24, n, 1);
    sizes[2] = 72;
    sizes[3] = 24;
    sizes[4] = product(32, n, 1);
    if (get_buffers(obj, view, names, sizes, 5, 2) < 0) return NULL;
    pb.n = n;
    pb.image = (const double *)view[0].buf;
    pb.objects = (const double *)view[1].buf;
    Py_BEGIN_ALLOW_THREADS
    outcome = gauss_newton(&pb, (double *)view[2].buf, (double *)view[3].buf,
                           (double *)view[4].buf, &iterations);
    Py_END_ALLOW_THREADS
    for (k = 0; k < 5; ++k) PyBuffer_Release(&view[k]);
    return Py_BuildValue("ii", outcome, iterations);
}

/* Residuals, lambda, and N = A^T A of the omega-phi-kappa design matrix (generated kernel at
 * the angles' cosines and sines trig[6], reduced coordinates X - c) at (R, c); returns the
 * sum of squared residuals. */
static double statistics_of(Py_ssize_t n, const double *image, const double *objects, double z,
                            const double r[9], const double c[3], const double trig[6],
                            double *res, double *lam, double nm[36])
{
    double in[RP3P_COLLINEARITY_IN_SIZE], out[RP3P_COLLINEARITY_OUT_SIZE], u[3], g[6] = {0};
    double cost = 0.0, sn[36] = {0};
    Py_ssize_t i;
    int j;
    in[RP3P_COLLINEARITY_IN_z] = z;
    for (j = 0; j < 6; ++j) in[RP3P_COLLINEARITY_IN_co + j] = trig[j];
    for (i = 0; i < n; ++i) {
        camera_frame(objects + 3 * i, r, c, u);
        lam[i] = -u[2] / z;
        res[2 * i] = image[2 * i] - u[0] / lam[i];
        res[2 * i + 1] = image[2 * i + 1] - u[1] / lam[i];
        cost += res[2 * i] * res[2 * i] + res[2 * i + 1] * res[2 * i + 1];
        for (j = 0; j < 3; ++j) in[RP3P_COLLINEARITY_IN_dX + j] = objects[3 * i + j] - c[j];
        collinearity(in, out);
        accumulate(out + RREF_J(dx_dX0), 0.0, sn, g);
        accumulate(out + RREF_J(dy_dX0), 0.0, sn, g);
    }
    for (i = 0; i < 6; ++i)
        for (j = 0; j < 6; ++j) nm[6 * i + j] = j < i ? sn[6 * j + i] : sn[6 * i + j];
    return cost;
}

PyDoc_STRVAR(statistics_doc,
"statistics(image, objects, z, rotation, centre, trig, residuals, lam, normal, n)\n"
"    -> sumsq\n"
"--\n\n"
"Residuals (n,2), scale factors (n,) and the normal matrix (6,6) of the design matrix in\n"
"(X0, Y0, Z0, omega, phi, kappa) at the pose (trig: cos and sin of omega, phi, kappa),\n"
"written into the given float64 buffers; returns the sum of squared residuals.");

static PyObject *statistics(PyObject *self, PyObject *args)
{
    static const char *names[8] = {"image", "objects", "rotation", "centre",
                                   "trig",  "residuals", "lam",    "normal"};
    PyObject *obj[8];
    Py_buffer view[8];
    Py_ssize_t n, sizes[8];
    double z, cost;
    int k;
    (void)self;
    if (!PyArg_ParseTuple(args, "OOdOOOOOOn", &obj[0], &obj[1], &z, &obj[2], &obj[3], &obj[4],
                          &obj[5], &obj[6], &obj[7], &n))
        return NULL;
    sizes[0] = product(16, n, 1);
    sizes[1] = product(24, n, 1);
    sizes[2] = 72;
    sizes[3] = 24;
    sizes[4] = 48;
    sizes[5] = product(16, n, 1);
    sizes[6] = product(8, n, 1);
    sizes[7] = 288;
    if (get_buffers(obj, view, names, sizes, 8, 5) < 0) return NULL;
    Py_BEGIN_ALLOW_THREADS
    cost = statistics_of(n, (const double *)view[0].buf, (const double *)view[1].buf, z,
                         (const double *)view[2].buf, (const double *)view[3].buf,
                         (const double *)view[4].buf, (double *)view[5].buf,
                         (double *)view[6].buf, (double *)view[7].buf);
    Py_END_ALLOW_THREADS
    for (k = 0; k < 8; ++k) PyBuffer_Release(&view[k]);
    return PyFloat_FromDouble(cost);
}

/* Q = N^-1 for the symmetric 6x6 N, equilibrated by sqrt(diag N) (as classical.precision)
 * and inverted through its Cholesky factor. Returns 0 (the caller takes numpy's pinv) where
 * N is not finite, a diagonal entry is <= 1e-280 or a pivot of the equilibrated matrix is
 * <= `pivot` (near rank deficiency, where the pseudo-inverse is the answer). */
static int cholesky_inverse(const double nm[36], double pivot, double q[36])
{
    double a[6][6], l[6][6] = {{0}}, w[6][6] = {{0}}, norms[6], t;
    int i, j, k;
    for (i = 0; i < 36; ++i)
        if (!isfinite(nm[i])) return 0;
    for (i = 0; i < 6; ++i) {
        if (!(nm[7 * i] > 1e-280)) return 0;
        norms[i] = sqrt(nm[7 * i]);
    }
    for (i = 0; i < 6; ++i)
        for (j = 0; j < 6; ++j) a[i][j] = nm[6 * i + j] / (norms[i] * norms[j]);
    for (j = 0; j < 6; ++j) { /* A = L L^T */
        t = a[j][j];
        for (k = 0; k < j; ++k) t -= l[j][k] * l[j][k];
        if (!(t > pivot)) return 0;
        l[j][j] = sqrt(t);
        for (i = j + 1; i < 6; ++i) {
            t = a[i][j];
            for (k = 0; k < j; ++k) t -= l[i][k] * l[j][k];
            l[i][j] = t / l[j][j];
        }
    }
    for (j = 0; j < 6; ++j) /* W = L^-1, column by column */
        for (i = j; i < 6; ++i) {
            t = i == j ? 1.0 : 0.0;
            for (k = j; k < i; ++k) t -= l[i][k] * w[k][j];
            w[i][j] = t / l[i][i];
        }
    for (i = 0; i < 6; ++i) /* Q = W^T W, back in the unequilibrated units */
        for (j = 0; j < 6; ++j) {
            t = 0.0;
            for (k = i > j ? i : j; k < 6; ++k) t += w[k][i] * w[k][j];
            q[6 * i + j] = t / (norms[i] * norms[j]);
        }
    return 1;
}

PyDoc_STRVAR(cofactor_doc,
"cofactor(normal, pivot, out) -> ok\n"
"--\n\n"
"The inverse (6,6) of the symmetric normal matrix (6,6), equilibrated by its diagonal and\n"
"inverted by Cholesky, into out; False (out undefined) where the numpy pseudo-inverse must\n"
"be taken: not finite, a diagonal entry <= 1e-280, or a pivot <= `pivot`.");

static PyObject *cofactor(PyObject *self, PyObject *args)
{
    static const char *names[2] = {"normal", "out"};
    static const Py_ssize_t sizes[2] = {288, 288};
    PyObject *obj[2];
    Py_buffer view[2];
    double pivot;
    int ok;
    (void)self;
    if (!PyArg_ParseTuple(args, "OdO", &obj[0], &pivot, &obj[1])) return NULL;
    if (get_buffers(obj, view, names, sizes, 2, 1) < 0) return NULL;
    ok = cholesky_inverse((const double *)view[0].buf, pivot, (double *)view[1].buf);
    PyBuffer_Release(&view[0]);
    PyBuffer_Release(&view[1]);
    return PyBool_FromLong(ok);
}

/* Mean squared reprojection error of every pose k < m over all points (INFINITY where a
 * point is behind the camera or an error is not finite), as the mean over
 * resect._squared_errors. */
static void mean_squared_errors(Py_ssize_t m, Py_ssize_t n, const double *rotations,
                                const double *centres, const double *image,
                                const double *objects, double z, double *out)
{
    Py_ssize_t k, i;
    double u[3], s, ex, ey, e2;
    for (k = 0; k < m; ++k) {
        const double *r = rotations + 9 * k, *c = centres + 3 * k;
        int bad = 0;
        s = 0.0;
        for (i = 0; i < n && !bad; ++i) {
            camera_frame(objects + 3 * i, r, c, u);
            ex = image[2 * i] - u[0] * (-z / u[2]);
            ey = image[2 * i + 1] - u[1] * (-z / u[2]);
            e2 = ex * ex + ey * ey;
            bad = !(u[2] < 0) || !isfinite(e2);
            s += e2;
        }
        out[k] = bad ? INFINITY : s / (double)n;
    }
}

PyDoc_STRVAR(scores_doc,
"scores(rotations, centres, image, objects, z, out, m, n)\n"
"--\n\n"
"Mean squared reprojection error over the n points of each of m poses (rotations (m,3,3),\n"
"centres (m,3)) into out (m,): INFINITY where a point is behind the camera.");

static PyObject *scores(PyObject *self, PyObject *args)
{
    static const char *names[5] = {"rotations", "centres", "image", "objects", "out"};
    PyObject *obj[5];
    Py_buffer view[5];
    Py_ssize_t m, n, sizes[5];
    double z;
    int k;
    (void)self;
    if (!PyArg_ParseTuple(args, "OOOOdOnn", &obj[0], &obj[1], &obj[2], &obj[3], &z, &obj[4], &m,
                          &n))
        return NULL;
    sizes[0] = product(72, m, 1);
    sizes[1] = product(24, m, 1);
    sizes[2] = product(16, n, 1);
    sizes[3] = product(24, n, 1);
    sizes[4] = product(8, m, 1);
    if (get_buffers(obj, view, names, sizes, 5, 4) < 0) return NULL;
    Py_BEGIN_ALLOW_THREADS
    mean_squared_errors(m, n, (const double *)view[0].buf, (const double *)view[1].buf,
                        (const double *)view[2].buf, (const double *)view[3].buf, z,
                        (double *)view[4].buf);
    Py_END_ALLOW_THREADS
    for (k = 0; k < 5; ++k) PyBuffer_Release(&view[k]);
    Py_RETURN_NONE;
}

/* numpy.maximum: NaN if either is NaN. */
static double nan_max(double a, double b)
{
    return (a != a || b != b) ? NAN : (a > b ? a : b);
}

/* _validation._norm_of of a 3-vector: pre-scaled by the largest |component|, in numpy's
 * operations (same rounding). */
static double scaled_norm(const double p[3])
{
    const double big = nan_max(nan_max(fabs(p[0]), fabs(p[1])), fabs(p[2]));
    const int positive = big > 0;
    const double scale = positive ? big : 1.0;
    double total = 0.0, u;
    int k;
    for (k = 0; k < 3; ++k) {
        u = positive ? p[k] / scale : 0.0;
        total = k == 0 ? u * u : total + u * u;
    }
    return big * sqrt(total);
}

/* The law-of-sines bounds of the spread rule (_validation._spread_reasons) for N problems of
 * n points: dist (N, n) = min over the picked j of d_ij / sin(theta_ij) (inf where not
 * defined), dmax (N,) the largest finite-or-inf d_ij seen. unit (N, n, 3) unit rays,
 * objects (N, n, 3), pick (P,) point indices. */
static void spread_bounds(Py_ssize_t nprob, Py_ssize_t n, Py_ssize_t npick, const double *unit,
                          const double *objects, const long long *pick, double *dist,
                          double *dmax)
{
    Py_ssize_t q, i, p;
    double d3[3], c3[3], d, sine, bound;
    for (q = 0; q < nprob; ++q) {
        const double *un = unit + 3 * n * q, *ob = objects + 3 * n * q;
        double top = 0.0;
        for (i = 0; i < n; ++i) dist[n * q + i] = INFINITY;
        for (p = 0; p < npick; ++p) {
            const Py_ssize_t j = (Py_ssize_t)pick[p];
            const double *a, *b = un + 3 * j;
            for (i = 0; i < n; ++i) {
                a = un + 3 * i;
                d3[0] = ob[3 * i] - ob[3 * j];
                d3[1] = ob[3 * i + 1] - ob[3 * j + 1];
                d3[2] = ob[3 * i + 2] - ob[3 * j + 2];
                d = scaled_norm(d3);
                c3[0] = a[1] * b[2] - a[2] * b[1];
                c3[1] = a[2] * b[0] - a[0] * b[2];
                c3[2] = a[0] * b[1] - a[1] * b[0];
                sine = scaled_norm(c3);
                bound = d > 0 ? d / sine : INFINITY;
                if (i == j || bound != bound) bound = INFINITY;
                if (bound < dist[n * q + i]) dist[n * q + i] = bound;
                d = isfinite(d) ? d : INFINITY;
                if (d > top) top = d;
            }
        }
        dmax[q] = top;
    }
}

PyDoc_STRVAR(spread_doc,
"spread(unit, objects, pick, dist, dmax, N, n, P)\n"
"--\n\n"
"The law-of-sines bounds of the spread rule: unit rays (N,n,3), objects (N,n,3) float64,\n"
"pick (P,) int64 point indices; writes dist (N,n) and dmax (N,).");

static PyObject *spread(PyObject *self, PyObject *args)
{
    static const char *names[5] = {"unit", "objects", "pick", "dist", "dmax"};
    PyObject *obj[5];
    Py_buffer view[5];
    Py_ssize_t nprob, n, npick, sizes[5], j;
    int k, ok = 1;
    (void)self;
    if (!PyArg_ParseTuple(args, "OOOOOnnn", &obj[0], &obj[1], &obj[2], &obj[3], &obj[4], &nprob,
                          &n, &npick))
        return NULL;
    sizes[0] = sizes[1] = product(24, nprob, n);
    sizes[2] = product(8, npick, 1);
    sizes[3] = product(8, nprob, n);
    sizes[4] = product(8, nprob, 1);
    if (get_buffers(obj, view, names, sizes, 5, 3) < 0) return NULL;
    for (j = 0; j < npick; ++j) {
        const long long v = ((const long long *)view[2].buf)[j];
        if (v < 0 || v >= n) ok = 0;
    }
    if (ok) {
        Py_BEGIN_ALLOW_THREADS
        spread_bounds(nprob, n, npick, (const double *)view[0].buf, (const double *)view[1].buf,
                      (const long long *)view[2].buf, (double *)view[3].buf,
                      (double *)view[4].buf);
        Py_END_ALLOW_THREADS
    }
    for (k = 0; k < 5; ++k) PyBuffer_Release(&view[k]);
    if (!ok) {
        PyErr_SetString(PyExc_ValueError, "pick: indices must be in [0, n)");
        return NULL;
    }
    Py_RETURN_NONE;
}

/* numpy's argmin (sign 1) or argmax (sign -1) of x[0], x[2], ..., x[2(n-1)]: the first
 * extreme value, or the first NaN. */
static Py_ssize_t arg_extreme(const double *x, Py_ssize_t n, int sign)
{
    Py_ssize_t i, best = 0;
    if (x[0] != x[0]) return 0;
    for (i = 1; i < n; ++i) {
        const double v = x[2 * i];
        if (v != v) return i;
        if (sign > 0 ? v < x[2 * best] : v > x[2 * best]) best = i;
    }
    return best;
}

/* The C part of the spread rule for one problem (_validation._spread_reasons): tangents
 * t = image / z (scratch + 3n), |v_i| / z (ray_len), the unit rays (scratch), the picked
 * points (the image's extreme ones, all for n <= 3), the bounds dist and dmax; returns
 * max |t|. scratch holds 5n doubles. */
static double spread_terms_of(Py_ssize_t n, const double *image, const double *objects,
                              double z, double *ray_len, double *scratch, double *dist,
                              double *dmax)
{
    double *unit = scratch, *t = scratch + 3 * n, ray[3], tangent = 0.0;
    long long pick[4];
    Py_ssize_t i, npick = 0, ends[4];
    int k, q, seen;
    for (i = 0; i < n; ++i) {
        t[2 * i] = image[2 * i] / z, t[2 * i + 1] = image[2 * i + 1] / z;
        tangent = nan_max(nan_max(tangent, fabs(t[2 * i])), fabs(t[2 * i + 1]));
        ray[0] = t[2 * i], ray[1] = t[2 * i + 1], ray[2] = -1.0;
        ray_len[i] = scaled_norm(ray);
        for (k = 0; k < 3; ++k) unit[3 * i + k] = ray[k] / ray_len[i];
    }
    ends[0] = arg_extreme(t, n, 1), ends[1] = arg_extreme(t + 1, n, 1);
    ends[2] = arg_extreme(t, n, -1), ends[3] = arg_extreme(t + 1, n, -1);
    for (i = 0; i < n; ++i) { /* sorted and unique, as np.unique; all points for n <= 3 */
        for (seen = n <= 3, q = 0; q < 4; ++q) seen |= ends[q] == i;
        if (seen) pick[npick++] = (long long)i;
    }
    spread_bounds(1, n, npick, unit, objects, pick, dist, dmax);
    return tangent;
}

PyDoc_STRVAR(spread_terms_doc,
"spread_terms(image, objects, z, ray_len, scratch, dist, n) -> (dmax, tangent)\n"
"--\n\n"
"The spread rule's terms of one problem: image (n,2), objects (n,3) float64; writes\n"
"ray_len (n,) = |v_i|/z and dist (n,) (scratch: 5n float64); returns the largest object\n"
"distance seen and max |t|.");

static PyObject *spread_terms(PyObject *self, PyObject *args)
{
    static const char *names[5] = {"image", "objects", "ray_len", "scratch", "dist"};
    PyObject *obj[5];
    Py_buffer view[5];
    Py_ssize_t n, sizes[5];
    double z, dmax = 0.0, tangent;
    int k;
    (void)self;
    if (!PyArg_ParseTuple(args, "OOdOOOn", &obj[0], &obj[1], &z, &obj[2], &obj[3], &obj[4], &n))
        return NULL;
    if (n < 1) {
        PyErr_SetString(PyExc_ValueError, "n: at least one point");
        return NULL;
    }
    sizes[0] = product(16, n, 1);
    sizes[1] = product(24, n, 1);
    sizes[2] = product(8, n, 1);
    sizes[3] = product(40, n, 1);
    sizes[4] = product(8, n, 1);
    if (get_buffers(obj, view, names, sizes, 5, 2) < 0) return NULL;
    tangent = spread_terms_of(n, (const double *)view[0].buf, (const double *)view[1].buf, z,
                              (double *)view[2].buf, (double *)view[3].buf,
                              (double *)view[4].buf, &dmax);
    for (k = 0; k < 5; ++k) PyBuffer_Release(&view[k]);
    return Py_BuildValue("dd", dmax, tangent);
}

/* solver._unit_rows of one vector: pre-scaled by its largest |component|, normalised. */
static void unit_row(const double v[3], double out[3])
{
    const double big = nan_max(nan_max(fabs(v[0]), fabs(v[1])), fabs(v[2]));
    double w[3], norm;
    int k;
    for (k = 0; k < 3; ++k) w[k] = v[k] / big;
    norm = sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2]);
    for (k = 0; k < 3; ++k) out[k] = w[k] / norm;
}

/* solver._sine_rows of one pair: |a x b|. */
static double sine_row(const double a[3], const double b[3])
{
    const double c0 = a[1] * b[2] - a[2] * b[1];
    const double c1 = a[2] * b[0] - a[0] * b[2];
    const double c2 = a[0] * b[1] - a[1] * b[0];
    return sqrt(c0 * c0 + c1 * c1 + c2 * c2);
}

/* solver.degenerate of one P3P problem (the same tests in the same operations): coincident
 * image or object points, collinear object points, rays closer than `parallel`. */
static int degenerate_one(const double im[6], const double ob[9], double z, double parallel)
{
    static const int pairs[3][2] = {{0, 1}, {1, 2}, {2, 0}};
    double d[2][3], e[3], v[3][3], ray[3];
    int p, i, j, k, bad = 0;
    for (p = 0; p < 3; ++p) {
        i = pairs[p][0], j = pairs[p][1];
        bad |= im[2 * i] == im[2 * j] && im[2 * i + 1] == im[2 * j + 1];
        bad |= ob[3 * i] == ob[3 * j] && ob[3 * i + 1] == ob[3 * j + 1] &&
               ob[3 * i + 2] == ob[3 * j + 2];
    }
    for (i = 0; i < 2; ++i) {
        for (k = 0; k < 3; ++k) e[k] = ob[3 * (i + 1) + k] - ob[k];
        unit_row(e, d[i]);
    }
    bad |= !(sine_row(d[0], d[1]) > 1e-12);
    for (i = 0; i < 3; ++i) {
        ray[0] = im[2 * i] / z, ray[1] = im[2 * i + 1] / z, ray[2] = -1.0;
        unit_row(ray, v[i]);
    }
    for (p = 0; p < 3; ++p) bad |= !(sine_row(v[pairs[p][0]], v[pairs[p][1]]) > parallel);
    return bad;
}

PyDoc_STRVAR(degenerate_doc,
"degenerate(image, objects, z, parallel, out, N)\n"
"--\n\n"
"solver.degenerate: image (N,3,2), objects (N,3,3), z (N,) float64; writes out (N,)\n"
"float64 (1.0 degenerate, 0.0 not).");

static PyObject *degenerate(PyObject *self, PyObject *args)
{
    static const char *names[4] = {"image", "objects", "z", "out"};
    PyObject *obj[4];
    Py_buffer view[4];
    Py_ssize_t nprob, sizes[4], q;
    double parallel;
    int k;
    (void)self;
    if (!PyArg_ParseTuple(args, "OOOdOn", &obj[0], &obj[1], &obj[2], &parallel, &obj[3], &nprob))
        return NULL;
    sizes[0] = product(48, nprob, 1);
    sizes[1] = product(72, nprob, 1);
    sizes[2] = product(8, nprob, 1);
    sizes[3] = product(8, nprob, 1);
    if (get_buffers(obj, view, names, sizes, 4, 3) < 0) return NULL;
    for (q = 0; q < nprob; ++q)
        ((double *)view[3].buf)[q] =
            degenerate_one((const double *)view[0].buf + 6 * q,
                           (const double *)view[1].buf + 9 * q,
                           ((const double *)view[2].buf)[q], parallel);
    for (k = 0; k < 4; ++k) PyBuffer_Release(&view[k]);
    Py_RETURN_NONE;
}

/* Python's max(a, b) and min(a, b): the first unless the second is larger (smaller). */
static double py_max(double a, double b) { return b > a ? b : a; }
static double py_min(double a, double b) { return b < a ? b : a; }

/* single._scaled: u = v / its largest |component|; returns that component. */
static double scaled_vector(const double v[3], double u[3])
{
    const double big = py_max(py_max(fabs(v[0]), fabs(v[1])), fabs(v[2]));
    const double inv = big > 0 ? 1.0 / big : 1.0;
    int k;
    for (k = 0; k < 3; ++k) u[k] = v[k] * inv;
    return big;
}

/* single._length and single._angle. */
static double length_of(const double u[3], double big)
{
    return big * sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]);
}

static double angle_of(const double a[3], const double b[3])
{
    const double cross[3] = {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2],
                             a[0] * b[1] - a[1] * b[0]};
    return atan2(length_of(cross, 1.0), a[0] * b[0] + a[1] * b[1] + a[2] * b[2]);
}

/* single.points_at_centre_of for one problem (the same tests in the same operations):
 * found[k] = 1.0 where a pose with point k at the centre exists and is not among the m
 * solutions `scales` (m x 3) whose valid[j] is nonzero. */
static void at_centre_one(const double im[6], const double ob[9], double z, double ratio,
                          const double *scales, const double *valid, Py_ssize_t m,
                          double found[3])
{
    double ray[3][3], size[3], spread, v[3];
    Py_ssize_t j;
    int i, k, c;
    for (i = 0; i < 3; ++i) {
        v[0] = im[2 * i] / z, v[1] = im[2 * i + 1] / z, v[2] = -1.0;
        size[i] = length_of(ray[i], scaled_vector(v, ray[i]));
    }
    spread = py_max(py_max(size[0], size[1]), size[2]) / py_min(py_min(size[0], size[1]), size[2]);
    for (k = 0; k < 3; ++k) {
        const int a = k == 0 ? 1 : 0, b = k == 2 ? 1 : 2; /* the other two, in order */
        double side_a[3], side_b[3], r_a, r_b, gap, tol;
        int close = 0;
        found[k] = 0.0;
        for (c = 0; c < 3; ++c) v[c] = ob[3 * a + c] - ob[3 * k + c];
        r_a = length_of(side_a, scaled_vector(v, side_a));
        for (c = 0; c < 3; ++c) v[c] = ob[3 * b + c] - ob[3 * k + c];
        r_b = length_of(side_b, scaled_vector(v, side_b));
        for (j = 0; j < m; ++j) {
            const double *s = scales + 3 * j;
            close |= valid[j] != 0.0 && s[k] <= 1e4 * ratio * py_max(py_max(s[0], s[1]), s[2]);
        }
        if (!(py_min(r_a, r_b) > 0) || close) continue;
        gap = fabs(angle_of(side_a, side_b) - angle_of(ray[a], ray[b]));
        tol = 4.0 * ratio * spread * (py_max(r_a, r_b) / py_min(r_a, r_b));
        found[k] = gap <= tol && tol < 1e-2;
    }
}

PyDoc_STRVAR(at_centre_doc,
"at_centre(image, objects, z, ratio, scales, valid, out, N, m)\n"
"--\n\n"
"single.points_at_centre_of for N problems: image (N,3,2), objects (N,3,3), z (N,),\n"
"scales (N,m,3), valid (N,m) float64 (nonzero: a solution); writes out (N,3) float64\n"
"(1.0 where a pose with that point at the centre exists and is not returned).");

static PyObject *at_centre(PyObject *self, PyObject *args)
{
    static const char *names[6] = {"image", "objects", "z", "scales", "valid", "out"};
    PyObject *obj[6];
    Py_buffer view[6];
    Py_ssize_t nprob, m, sizes[6], q;
    double ratio;
    int k;
    (void)self;
    if (!PyArg_ParseTuple(args, "OOOdOOOnn", &obj[0], &obj[1], &obj[2], &ratio, &obj[3],
                          &obj[4], &obj[5], &nprob, &m))
        return NULL;
    sizes[0] = product(48, nprob, 1);
    sizes[1] = product(72, nprob, 1);
    sizes[2] = product(8, nprob, 1);
    sizes[3] = product(24, m, nprob);
    sizes[4] = product(8, m, nprob);
    sizes[5] = product(24, nprob, 1);
    if (get_buffers(obj, view, names, sizes, 6, 5) < 0) return NULL;
    for (q = 0; q < nprob; ++q)
        at_centre_one((const double *)view[0].buf + 6 * q, (const double *)view[1].buf + 9 * q,
                      ((const double *)view[2].buf)[q], ratio,
                      (const double *)view[3].buf + 3 * m * q,
                      (const double *)view[4].buf + m * q, m, (double *)view[5].buf + 3 * q);
    for (k = 0; k < 6; ++k) PyBuffer_Release(&view[k]);
    Py_RETURN_NONE;
}

/* resect.triple_scores: the image-triangle area (units of z^2) of each triple, -1 where the
 * object triangle of the unit-scaled points has area <= threshold; numpy's operations. */
static void score_triples(Py_ssize_t m, const double *image, double z, const double *unit,
                          const long long *triples, double threshold, double *out)
{
    Py_ssize_t t;
    int k;
    for (t = 0; t < m; ++t) {
        const long long *ix = triples + 3 * t;
        double v[3][2], e1[3], e2[3], x[3], area, oa;
        int q;
        for (q = 0; q < 3; ++q)
            for (k = 0; k < 2; ++k) v[q][k] = image[2 * ix[q] + k] / z;
        area = 0.5 * fabs((v[1][0] - v[0][0]) * (v[2][1] - v[0][1]) -
                          (v[1][1] - v[0][1]) * (v[2][0] - v[0][0]));
        for (k = 0; k < 3; ++k) {
            e1[k] = unit[3 * ix[1] + k] - unit[3 * ix[0] + k];
            e2[k] = unit[3 * ix[2] + k] - unit[3 * ix[0] + k];
        }
        x[0] = e1[1] * e2[2] - e1[2] * e2[1];
        x[1] = e1[2] * e2[0] - e1[0] * e2[2];
        x[2] = e1[0] * e2[1] - e1[1] * e2[0];
        oa = 0.5 * sqrt(x[0] * x[0] + x[1] * x[1] + x[2] * x[2]);
        out[t] = oa > threshold ? area : -1.0;
    }
}

PyDoc_STRVAR(triples_doc,
"triples(image, z, unit, triples, threshold, out, n, m)\n"
"--\n\n"
"resect.triple_scores: image (n,2), unit-scaled centred objects (n,3) float64, triples\n"
"(m,3) int64 indices in [0, n); writes out (m,).");

static PyObject *triples(PyObject *self, PyObject *args)
{
    static const char *names[4] = {"image", "unit", "triples", "out"};
    PyObject *obj[4];
    Py_buffer view[4];
    Py_ssize_t n, m, sizes[4], j;
    double z, threshold;
    int k, ok = 1;
    (void)self;
    if (!PyArg_ParseTuple(args, "OdOOdOnn", &obj[0], &z, &obj[1], &obj[2], &threshold, &obj[3],
                          &n, &m))
        return NULL;
    sizes[0] = product(16, n, 1);
    sizes[1] = product(24, n, 1);
    sizes[2] = product(24, m, 1);
    sizes[3] = product(8, m, 1);
    if (get_buffers(obj, view, names, sizes, 4, 3) < 0) return NULL;
    for (j = 0; j < 3 * m; ++j) {
        const long long v = ((const long long *)view[2].buf)[j];
        if (v < 0 || v >= n) ok = 0;
    }
    if (ok)
        score_triples(m, (const double *)view[0].buf, z, (const double *)view[1].buf,
                      (const long long *)view[2].buf, threshold, (double *)view[3].buf);
    for (k = 0; k < 4; ++k) PyBuffer_Release(&view[k]);
    if (!ok) {
        PyErr_SetString(PyExc_ValueError, "triples: indices must be in [0, n)");
        return NULL;
    }
    Py_RETURN_NONE;
}

static PyMethodDef methods[] = {
    {"refine", refine, METH_VARARGS, refine_doc},
    {"statistics", statistics, METH_VARARGS, statistics_doc},
    {"scores", scores, METH_VARARGS, scores_doc},
    {"spread", spread, METH_VARARGS, spread_doc},
    {"spread_terms", spread_terms, METH_VARARGS, spread_terms_doc},
    {"triples", triples, METH_VARARGS, triples_doc},
    {"degenerate", degenerate, METH_VARARGS, degenerate_doc},
    {"at_centre", at_centre, METH_VARARGS, at_centre_doc},
    {"cofactor", cofactor, METH_VARARGS, cofactor_doc},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module = {
    PyModuleDef_HEAD_INIT,
    "resection._refine_c",
    "Gauss-Newton refinement and statistics of resection.resect in C; see "
    "resection.compiled_refine.",
    -1,
    methods,
    NULL,
    NULL,
    NULL,
    NULL,
};

PyMODINIT_FUNC PyInit__refine_c(void)
{
    PyObject *m = PyModule_Create(&module);
    if (m == NULL) return NULL;
    /* SHA-256 (hex) of the generated resection_collinearity.h this module was compiled from */
    if (PyModule_AddStringConstant(m, "SOURCE_DIGEST",
                                   RREF_EXPAND_STRING(RESECTION_REFINE_SOURCE_DIGEST)) < 0) {
        Py_DECREF(m);
        return NULL;
    }
    return m;
}
