/* Three-point space resection after Zavoti: the hand-written driver around the generated
 * kernels. The generator (derivations.codegen.c_backend) emits this file as
 * src/resection/_generated/c/resection_p3p.c with the #include of the kernels replaced by
 * the kernels themselves; on its own it compiles against a generated resection_p3p_kernels.h
 * (tests/test_c_export.py). It mirrors the numpy driver resection/p3p.py stage by stage
 * (normalise, candidates, polish, rotation, collect) and resection/quartic.py.
 *
 * Kernel inputs and outputs are addressed by the generated offsets RP3P_<KERNEL>_IN_<name> /
 * _OUT_<name> (and _IN_<BLOCK> for a contiguous block, e.g. GD = g11 .. d31, LAM = lambda),
 * the tolerances are the generated RP3P_<NAME> constants of derivations.codegen.constants.
 */
#include "resection_p3p.h"

#include <float.h>
#include <math.h>
#include <stddef.h>

#include "resection_p3p_kernels.h"

/* One buffer serves back_substitution (g, d, v) and fallback_scale (g, d, lambda1): their
 * layouts must agree. Another serves the kernels of eq. 12 in eq. 11's form, which read
 * (image, image differences, D, lambda). */
#define RP3P_EQ12_SIZE RP3P_BACK_SUBSTITUTION_IN_SIZE
#define RP3P_EQ12_GD RP3P_BACK_SUBSTITUTION_IN_GD
#define RP3P_EQ12_LAM RP3P_BACK_SUBSTITUTION_IN_v
#define RP3P_SIDE_SIZE RP3P_SIDE_RESIDUAL_IN_SIZE
#define RP3P_SIDE_LAM RP3P_SIDE_RESIDUAL_IN_LAM
#if RP3P_FALLBACK_SCALE_IN_GD != RP3P_EQ12_GD || RP3P_FALLBACK_SCALE_IN_lam1 != RP3P_EQ12_LAM ||    \
    RP3P_SIDE_NEWTON_STEP_IN_SIZE != RP3P_SIDE_SIZE || RP3P_SIDE_JACOBIAN_IN_SIZE != RP3P_SIDE_SIZE || \
    RP3P_SIDE_NEWTON_STEP_IN_LAM != RP3P_SIDE_LAM || RP3P_SIDE_JACOBIAN_IN_LAM != RP3P_SIDE_LAM ||  \
    RP3P_SIDE_NEWTON_STEP_IN_DIST != RP3P_SIDE_RESIDUAL_IN_DIST ||                                \
    RP3P_SIDE_JACOBIAN_IN_DIST != RP3P_SIDE_RESIDUAL_IN_DIST ||                                   \
    RP3P_SIDE_NEWTON_STEP_IN_IMAGE != RP3P_SIDE_RESIDUAL_IN_IMAGE ||                              \
    RP3P_SIDE_JACOBIAN_IN_IMAGE != RP3P_SIDE_RESIDUAL_IN_IMAGE ||                                 \
    RP3P_SIDE_NEWTON_STEP_IN_SIDE != RP3P_SIDE_RESIDUAL_IN_SIDE ||                                \
    RP3P_SIDE_JACOBIAN_IN_SIDE != RP3P_SIDE_RESIDUAL_IN_SIDE
#error "the eq. 12 kernels no longer share the input layout the driver assumes"
#endif
/* Outputs read as vectors from index 0: lambda steps, the row-major Jacobian. */
#if RP3P_SIDE_NEWTON_STEP_OUT_dlam1 != 0 || RP3P_SIDE_JACOBIAN_OUT_j11 != 0 || \
    RP3P_SIDE_JACOBIAN_OUT_j21 != 3 || RP3P_SIDE_JACOBIAN_OUT_j31 != 6 ||    \
    RP3P_ALIGNMENT_OUT_r11 != 0 || RP3P_BACK_SUBSTITUTION_OUT_lam1 != 0 ||    \
    RP3P_POINT_CENTRES_OUT_X0_1 != 0 || RP3P_MEAN_CENTRE_OUT_X0 != 0
#error "a kernel's outputs are no longer in the order the driver reads them"
#endif
#define RP3P_GD_SIZE RP3P_SCALE_SYSTEM_OUT_SIZE
#define RP3P_IMAGE_SIZE 7 /* x1, y1, x2, y2, x3, y3, z: the IMAGE blocks */

/* Largest real root of x^3 + b x^2 + c x + d (Cardano / trigonometric; not polished: the
 * Newton steps on eq. 12 that follow polish lambda, see resection/quartic.py). */
static double rp3p_cubic_largest_root(double b, double c, double d)
{
    /* (constant reciprocals: a division by 3 or 27 costs a true division in IEEE C) */
    const double p = c - b * b * (1.0 / 3.0);
    const double q = (b * b * (2.0 / 27.0) - c * (1.0 / 3.0)) * b + d;
    const double disc = 0.25 * q * q + p * p * p * (1.0 / 27.0);
    double x;
    if (disc > 0) {
        /* Cardano with one cube root: the larger-magnitude term, the other from their product */
        const double big = -0.5 * q - copysign(sqrt(disc), q);
        const double w = cbrt(big);
        x = w != 0 ? w - p / (3.0 * w) : 0.0;
    } else {
        const double rho = sqrt(p < 0 ? p * (-1.0 / 3.0) : 0.0);
        double ca = rho > 0 ? -0.5 * q / (rho * rho * rho) : 0.0;
        ca = ca > 1.0 ? 1.0 : (ca < -1.0 ? -1.0 : ca);
        x = 2.0 * rho * cos(acos(ca) * (1.0 / 3.0));
    }
    return x - b * (1.0 / 3.0);
}

/* Real roots and near-real candidates of e[0] u^4 + ... + e[4] (Ferrari). Not polished: the
 * Newton steps on eq. 12 that follow polish lambda, and with it u, at no extra cost. */
static int rp3p_quartic_roots(const double e[5], double roots[4])
{
    double b, c, d, ee, bb, p, q, r, m, s2, t, k[5], inv;
    int n = 0, sgn, i, flip;
    if (!isfinite(e[0]) || !isfinite(e[1]) || !isfinite(e[2]) || !isfinite(e[3]) ||
        !isfinite(e[4]))
        return 0;
    /* Ferrari loses the ordinary roots when one root is huge (e[0] ~ 0): then solve the
     * reversed polynomial, whose roots are 1/u, and invert */
    flip = fabs(e[4]) > fabs(e[0]);
    for (i = 0; i < 5; ++i) k[i] = e[i + flip * (4 - 2 * i)]; /* (no branch on flip) */
    if (!(k[0] != 0)) return 0;
    inv = 1.0 / k[0];
    b = k[1] * inv;
    c = k[2] * inv;
    d = k[3] * inv;
    ee = k[4] * inv;
    bb = b * b;
    p = c - 0.375 * bb;
    q = (0.125 * bb - 0.5 * c) * b + d;
    r = ((-0.01171875 * bb + 0.0625 * c) * b - 0.25 * d) * b + ee;
    m = rp3p_cubic_largest_root(p, 0.25 * p * p - r, -0.125 * q * q);
    if (!(m > 0)) m = 0.0;
    s2 = sqrt(2.0 * m);
    t = (m + 0.5 * p) * (m + 0.5 * p) - r;
    t = copysign(sqrt(t > 0 ? t : 0.0), q);
    for (sgn = -1; sgn <= 1; sgn += 2) {
        const double bq = sgn * s2;
        const double cq = 0.5 * p + m - sgn * t;
        const double disc = bq * bq - 4.0 * cq;
        const double sd = sqrt(fabs(disc));
        if (disc >= 0) {
            const double y1 = -0.5 * (bq + copysign(sd, bq));
            const double y2 = y1 != 0 ? cq / y1 : -0.5 * (bq - copysign(sd, bq));
            roots[n++] = y1 - 0.25 * b;
            roots[n++] = y2 - 0.25 * b;
        } else if (0.5 * sd <= RP3P_NEAR_REAL * (1.0 + fabs(0.5 * bq))) {
            /* near-real pair a +- ib: two close real roots merged by rounding lie near a +- b */
            roots[n++] = -0.5 * bq - 0.5 * sd - 0.25 * b;
            roots[n++] = -0.5 * bq + 0.5 * sd - 0.25 * b;
        }
    }
    if (flip)
        for (i = 0; i < n; ++i) roots[i] = 1.0 / roots[i];
    return n;
}

/* All n values finite: v * 0 is 0 for a finite v and NaN otherwise (branch-free). */
static inline int rp3p_finite(const double *v, int n)
{
    double z = 0.0;
    int i;
    for (i = 0; i < n; ++i) z += v[i] * 0.0;
    return z == 0.0;
}

/* max_ij |F_ij| w_ij (branch-free selects: also the lanes of the batch use it) */
static inline double rp3p_worst(double f12, double f23, double f31, double w0, double w1, double w2)
{
    const double r0 = fabs(f12) * w0, r1 = fabs(f23) * w1, r2 = fabs(f31) * w2;
    return r0 > r1 ? (r0 > r2 ? r0 : r2) : (r1 > r2 ? r1 : r2);
}

/* Largest relative residual |F_ij| / d_ij of eq. 12 in eq. 11's form at in = (image, image
 * differences, D, lambda); w = 1 / d. */
static double rp3p_residual(const double in[RP3P_SIDE_SIZE], const double w[3])
{
    double f[RP3P_SIDE_RESIDUAL_OUT_SIZE];
    side_residual(in, f);
    return rp3p_worst(f[RP3P_SIDE_RESIDUAL_OUT_f12], f[RP3P_SIDE_RESIDUAL_OUT_f23],
                      f[RP3P_SIDE_RESIDUAL_OUT_f31], w[0], w[1], w[2]);
}

/* The two roots mid -+ root of eq. 12 for the fallback factor from lambda1 (fallback_scale
 * on g, d); root is 0 for a complex pair. */
static double rp3p_fallback_roots(const double gd[RP3P_GD_SIZE], double lam1, double *root)
{
    double quad[RP3P_FALLBACK_SCALE_OUT_SIZE], in[RP3P_FALLBACK_SCALE_IN_SIZE];
    int i;
    for (i = 0; i < RP3P_GD_SIZE; ++i) in[RP3P_FALLBACK_SCALE_IN_GD + i] = gd[i];
    in[RP3P_FALLBACK_SCALE_IN_lam1] = lam1;
    fallback_scale(in, quad);
    *root = sqrt(quad[RP3P_FALLBACK_SCALE_OUT_rad2] > 0 ? quad[RP3P_FALLBACK_SCALE_OUT_rad2] : 0.0);
    return quad[RP3P_FALLBACK_SCALE_OUT_mid];
}

/* The fallback factor lambda_k (k = RP3P_FALLBACK_INDEX) from lambda1 by eq. 12: of the two
 * roots, the positive one with the smaller residual replaces lambda_k in `in` if that
 * residual is below res; returns the residual kept. */
static double rp3p_better_fallback(const double gd[RP3P_GD_SIZE], double in[RP3P_SIDE_SIZE],
                                   const double w[3], double res)
{
    double *fb = in + RP3P_SIDE_LAM + RP3P_FALLBACK_INDEX, keep = *fb, root, mid;
    int sg;
    mid = rp3p_fallback_roots(gd, in[RP3P_SIDE_LAM], &root);
    for (sg = -1; sg <= 1; sg += 2) {
        double rb;
        *fb = mid + sg * root;
        rb = rp3p_residual(in, w);
        if (rb < res && *fb > 0) { /* only a positive one is physical */
            res = rb;
            keep = *fb;
        }
    }
    *fb = keep;
    return res;
}

/* Mean centre and the squared backward error max_i |X0_i - X0|^2 / |lambda_i v_i|^2 (rad^2),
 * see p3p.py; range[i] = |lambda_i v_i|^2. Squared: compared with squared tolerances. */
static double rp3p_backward(const double cen[RP3P_POINT_CENTRES_OUT_SIZE], const double range[3],
                            double mean[3])
{
    static const int at[3] = {RP3P_POINT_CENTRES_OUT_X0_1, RP3P_POINT_CENTRES_OUT_X0_2,
                              RP3P_POINT_CENTRES_OUT_X0_3}; /* (X0, Y0, Z0) of point i */
    double err = 0.0;
    int i, c;
    for (c = 0; c < 3; ++c)
        mean[c] = (cen[at[0] + c] + cen[at[1] + c] + cen[at[2] + c]) * (1.0 / 3.0);
    for (i = 0; i < 3; ++i) {
        const double d0 = cen[at[i]] - mean[0], d1 = cen[at[i] + 1] - mean[1];
        const double d2 = cen[at[i] + 2] - mean[2];
        const double e = (d0 * d0 + d1 * d1 + d2 * d2) / range[i];
        if (!(e <= err)) err = e;
    }
    return err;
}

/* Orthonormal frame of a triangle: e1 along side 12, e2 along the height of point 3 over it
 * (Gram-Schmidt twice: orthogonal to rounding even for a sliver), e3 = e1 x e2. */
static void rp3p_frame(double p[3][3], double e[3][3])
{
    double n, t;
    int c, it;
    for (c = 0; c < 3; ++c) {
        e[0][c] = p[0][c] - p[1][c];
        e[1][c] = p[2][c] - p[0][c];
    }
    n = 1.0 / sqrt(e[0][0] * e[0][0] + e[0][1] * e[0][1] + e[0][2] * e[0][2]);
    for (c = 0; c < 3; ++c) e[0][c] *= n;
    for (it = 0; it < 2; ++it) {
        t = e[1][0] * e[0][0] + e[1][1] * e[0][1] + e[1][2] * e[0][2];
        for (c = 0; c < 3; ++c) e[1][c] -= t * e[0][c];
    }
    n = 1.0 / sqrt(e[1][0] * e[1][0] + e[1][1] * e[1][1] + e[1][2] * e[1][2]);
    for (c = 0; c < 3; ++c) e[1][c] *= n;
    e[2][0] = e[0][1] * e[1][2] - e[0][2] * e[1][1];
    e[2][1] = e[0][2] * e[1][0] - e[0][0] * e[1][2];
    e[2][2] = e[0][0] * e[1][1] - e[0][1] * e[1][0];
}

/* The per-point centres X0_i = X_i - lambda_i R v_i of eq. 16 for a rotation R (row-major);
 * image = (x1, y1, x2, y2, x3, y3, z). */
static void rp3p_centres(double obj[3][3], const double image[RP3P_IMAGE_SIZE],
                         const double lam[3], const double r[9],
                         double cen[RP3P_POINT_CENTRES_OUT_SIZE])
{
    double in[RP3P_POINT_CENTRES_IN_SIZE];
    int i, c;
    for (i = 0; i < 9; ++i) in[RP3P_POINT_CENTRES_IN_ROT + i] = r[i];
    for (i = 0; i < 3; ++i) in[RP3P_POINT_CENTRES_IN_LAM + i] = lam[i];
    for (i = 0; i < RP3P_IMAGE_SIZE; ++i) in[RP3P_POINT_CENTRES_IN_IMAGE + i] = image[i];
    for (i = 0; i < 3; ++i)
        for (c = 0; c < 3; ++c) in[RP3P_POINT_CENTRES_IN_POINTS + 3 * i + c] = obj[i][c];
    point_centres(in, cen);
}

/* R and the per-point centres for known lambda from eq. 6 (X_i - X_j = R (lambda_i v_i -
 * lambda_j v_j)): R maps the frame of the camera-frame triangle onto that of the object
 * triangle (see _triad in resection/p3p.py). */
static void rp3p_triad(double obj[3][3], double big[3][3], const double image[RP3P_IMAGE_SIZE],
                       const double lam[3], double r[9], double cen[RP3P_POINT_CENTRES_OUT_SIZE])
{
    double p[3][3], small[3][3];
    int i, row, col;
    for (i = 0; i < 3; ++i) {
        p[i][0] = lam[i] * image[2 * i];
        p[i][1] = lam[i] * image[2 * i + 1];
        p[i][2] = -lam[i];
    }
    rp3p_frame(p, small);
    for (row = 0; row < 3; ++row)
        for (col = 0; col < 3; ++col)
            r[3 * row + col] = big[0][row] * small[0][col] + big[1][row] * small[1][col] +
                               big[2][row] * small[2][col];
    rp3p_centres(obj, image, lam, r, cen);
}

/* One Newton-Schulz step of the orthonormalisation kernel on a row-major R (in place);
 * returns the orthogonality defect of the R given (NaN for a non-finite R). */
static double rp3p_orthonormalise(double r[9])
{
    double out[RP3P_ORTHONORMALISATION_OUT_SIZE];
    int i;
    orthonormalisation(r, out);
    for (i = 0; i < 9; ++i) r[i] = out[RP3P_ORTHONORMALISATION_OUT_ROT + i];
    return out[RP3P_ORTHONORMALISATION_OUT_defect];
}

/* The unit null direction of the rows (transpose = 0) or the columns (1) of J: the largest
 * cross product of two of them; 0 where J vanishes. */
static int rp3p_null(const double jac[9], int transpose, double v[3])
{
    double best = -1.0;
    int a, i;
    for (a = 0; a < 3; ++a) {
        const int b = (a + 1) % 3;
        double r[2][3], x[3], size;
        for (i = 0; i < 3; ++i) {
            r[0][i] = transpose ? jac[3 * i + a] : jac[3 * a + i];
            r[1][i] = transpose ? jac[3 * i + b] : jac[3 * b + i];
        }
        x[0] = r[0][1] * r[1][2] - r[0][2] * r[1][1];
        x[1] = r[0][2] * r[1][0] - r[0][0] * r[1][2];
        x[2] = r[0][0] * r[1][1] - r[0][1] * r[1][0];
        size = sqrt(x[0] * x[0] + x[1] * x[1] + x[2] * x[2]);
        if (size > best) {
            best = size;
            for (i = 0; i < 3; ++i) v[i] = x[i];
        }
    }
    if (!(best > 0)) return 0;
    for (i = 0; i < 3; ++i) v[i] /= best;
    return 1;
}

/* Start for a second solution of eq. 12 near the solution lam (see _second_root in
 * resection/p3p.py): F(lam + t n) = t J n + t^2 Q(n) with Q the quadratic part (F at d = 0),
 * J the generated Jacobian of eq. 12, n and u the null directions of J (rows / columns),
 * t = -u.Jn / u.Q(n). Returns 0 where there is none. */
static int rp3p_second_root(const double side[RP3P_SIDE_SIZE], const double lam[3], double out[3])
{
    double in[RP3P_SIDE_SIZE], q0[RP3P_SIDE_SIZE], qv[RP3P_SIDE_RESIDUAL_OUT_SIZE];
    double jac[RP3P_SIDE_JACOBIAN_OUT_SIZE], n[3], u[3], jn = 0.0, qn = 0.0, t;
    int i;
    for (i = 0; i < RP3P_SIDE_SIZE; ++i) in[i] = q0[i] = side[i];
    for (i = 0; i < 3; ++i) { /* D = 0: the quadratic part */
        q0[RP3P_SIDE_RESIDUAL_IN_DIST + i] = 0.0;
        in[RP3P_SIDE_LAM + i] = lam[i];
    }
    side_jacobian(in, jac);
    if (!rp3p_null(jac, 0, n) || !rp3p_null(jac, 1, u)) return 0;
    for (i = 0; i < 3; ++i) q0[RP3P_SIDE_LAM + i] = n[i];
    side_residual(q0, qv);
    for (i = 0; i < 3; ++i) {
        const double *row = jac + 3 * i;
        jn += u[i] * (row[0] * n[0] + row[1] * n[1] + row[2] * n[2]);
        qn += u[i] * qv[i];
    }
    t = -jn / qn;
    if (!isfinite(t) || t == 0) return 0;
    for (i = 0; i < 3; ++i) out[i] = lam[i] + t * n[i];
    return rp3p_finite(out, 3);
}

/* One problem, normalised, and what its stages share (a local of the caller: no globals). */
struct rp3p_problem {
    double obj[3][3];                        /* object points, centred, largest offset 1 */
    double centroid[3], scale, inv_z;        /* the normalisation (rp3p_put, rp3p_scales) */
    double data[RP3P_SCALE_SYSTEM_IN_SIZE];  /* x/z, y/z, z = 1 and the differences of eq. 7 */
    double gd[RP3P_GD_SIZE], w[3];           /* g and d of eq. 12, w = 1 / d */
    double side[RP3P_SIDE_SIZE];             /* eq. 11's form: image, differences, D */
    double lip2;                             /* L^2 / 4, L the Lipschitz constant of J */
    double roots[4], extra[4][3];            /* eliminant roots; second candidates (lambda) */
    int nroots, nextra, twin[4], second[4];  /* twin: near-double root; second: from one */
    double ain[RP3P_ALIGNMENT_IN_SIZE];      /* alignment input: B^-1 and the image block */
    double cin[RP3P_MEAN_CENTRE_IN_SIZE];    /* mean_centre input: mean point, image block */
    double objframe[3][3];                   /* the object side of the triad, once needed */
    int have_frame;
    int perm[3], first;                      /* canonical order; where the caller's point 1 is */
};

/* Stage normalise: checks the input; image vectors (x/z, y/z, -1); objects centred, largest
 * offset 1 (no squares: none overflow at 1e200 or underflow at 1e-200); the object side of
 * the alignment, B^-1 of the sides D1 = X12, D2 = X31, and the mean object point. */
static int rp3p_normalise(const double image[3][2], const double object[3][3], double z,
                          struct rp3p_problem *p)
{
    double big = 0.0, inv, sides[RP3P_OBJECT_DUAL_BASIS_IN_SIZE];
    double *img = p->data + RP3P_SCALE_SYSTEM_IN_IMAGE;
    int i, c;
    if (!(z > 0) || !isfinite(z)) return 0;
    for (i = 0; i < 3; ++i)
        if (!rp3p_finite(image[i], 2) || !rp3p_finite(object[i], 3)) return 0;
    for (c = 0; c < 3; ++c) p->centroid[c] = 0.0;
    for (i = 0; i < 3; ++i)
        for (c = 0; c < 3; ++c) p->centroid[c] += object[i][c] * (1.0 / 3.0);
    for (i = 0; i < 3; ++i)
        for (c = 0; c < 3; ++c) {
            const double a = fabs(object[i][c] - p->centroid[c]);
            big = a > big ? a : big;
        }
    if (!(big > 0) || !isfinite(big)) return 0;
    p->scale = big;
    inv = 1.0 / p->scale; /* (one division; the products below are exact scalings up to rounding) */
    p->inv_z = 1.0 / z;
    for (i = 0; i < 3; ++i) {
        img[2 * i] = image[i][0] * p->inv_z;
        img[2 * i + 1] = image[i][1] * p->inv_z;
        for (c = 0; c < 3; ++c) p->obj[i][c] = (object[i][c] - p->centroid[c]) * inv;
    }
    img[6] = 1.0;
    for (i = 0; i < 3; ++i) /* eq. 7, pairs (1, 2), (2, 3), (3, 1) */
        for (c = 0; c < 3; ++c)
            p->data[RP3P_SCALE_SYSTEM_IN_DIFFS + 3 * i + c] = p->obj[i][c] - p->obj[(i + 1) % 3][c];
    for (c = 0; c < 3; ++c) {
        sides[RP3P_OBJECT_DUAL_BASIS_IN_X12 + c] = p->data[RP3P_SCALE_SYSTEM_IN_X12 + c];
        sides[RP3P_OBJECT_DUAL_BASIS_IN_X31 + c] = p->data[RP3P_SCALE_SYSTEM_IN_X31 + c];
        p->cin[RP3P_MEAN_CENTRE_IN_MEAN + c] =
            (p->obj[0][c] + p->obj[1][c] + p->obj[2][c]) * (1.0 / 3.0);
    }
    object_dual_basis(sides, p->ain + RP3P_ALIGNMENT_IN_DUAL);
    for (i = 0; i < RP3P_IMAGE_SIZE; ++i)
        p->ain[RP3P_ALIGNMENT_IN_IMAGE + i] = p->cin[RP3P_MEAN_CENTRE_IN_IMAGE + i] = img[i];
    p->have_frame = 0;
    return 1;
}

/* Marks each root of the eliminant that another root (nearly) equals; no second candidates
 * yet. */
static void rp3p_twins(struct rp3p_problem *p)
{
    int i, j;
    p->nextra = 0;
    for (j = 0; j < 4; ++j) p->second[j] = 0;
    for (j = 0; j < p->nroots; ++j) {
        p->twin[j] = 0;
        for (i = 0; i < p->nroots; ++i)
            if (i != j && fabs(p->roots[i] - p->roots[j]) <= RP3P_TWIN * fabs(p->roots[j]))
                p->twin[j] = 1;
    }
}

/* What the stages after candidates read of g, d: w = 1 / d, eq. 11's form (image, image
 * differences, D) and lip2 = L^2 / 4, L the Lipschitz constant of J. */
static void rp3p_side_data(struct rp3p_problem *p)
{
    const double *img = p->data + RP3P_SCALE_SYSTEM_IN_IMAGE;
    int i;
    for (i = 0; i < 3; ++i) {
        p->w[i] = 1.0 / p->gd[RP3P_SCALE_SYSTEM_OUT_d12 + i];
        p->side[RP3P_SIDE_RESIDUAL_IN_DIST + i] = p->gd[RP3P_SCALE_SYSTEM_OUT_d12 + i];
        /* eq. 11's form: the image differences x_i - x_j, y_i - y_j (eq. 7) */
        p->side[RP3P_SIDE_RESIDUAL_IN_SIDE + 2 * i] = img[2 * i] - img[2 * ((i + 1) % 3)];
        p->side[RP3P_SIDE_RESIDUAL_IN_SIDE + 2 * i + 1] =
            img[2 * i + 1] - img[2 * ((i + 1) % 3) + 1];
    }
    for (i = 0; i < RP3P_IMAGE_SIZE; ++i) p->side[RP3P_SIDE_RESIDUAL_IN_IMAGE + i] = img[i];
    p->lip2 = 0.0;
    for (i = 0; i < 3; ++i) { /* sum_ij (|v_i| + |v_j|)^2 (|v_i|^2 + |v_j|^2) */
        const int k = (i + 1) % 3;
        const double si = img[2 * i] * img[2 * i] + img[2 * i + 1] * img[2 * i + 1] + 1.0;
        const double sk = img[2 * k] * img[2 * k] + img[2 * k + 1] * img[2 * k + 1] + 1.0;
        const double t = sqrt(si) + sqrt(sk);
        p->lip2 += t * t * (si + sk);
    }
}

/* Stage candidates: g, d of eq. 12 and the roots of the eliminant, each marked twin when
 * another root is (nearly) equal: two solutions sharing v, e.g. lambda1 = lambda3, where the
 * linear back-substitution of the fallback factor is 0/0 (treated as failed in rp3p_start). */
static void rp3p_candidates(struct rp3p_problem *p)
{
    double e[RP3P_ELIMINANT_OUT_SIZE];
    scale_system(p->data, p->gd);
    rp3p_side_data(p);
    eliminant(p->gd, e);
    p->nroots = rp3p_quartic_roots(e, p->roots);
    rp3p_twins(p);
}

/* Adds lam with the fallback factor replaced by value as a second candidate (up to four). */
static void rp3p_add_extra(struct rp3p_problem *p, const double lam[3], double value)
{
    int i;
    if (p->nextra >= 4) return;
    for (i = 0; i < 3; ++i) p->extra[p->nextra][i] = lam[i];
    p->extra[p->nextra++][RP3P_FALLBACK_INDEX] = value;
}

/* The back-substitution of root j failed (0/0 where two solutions share the root, e.g. two
 * points at equal depth) or the root is a twin: lambda_k from eq. 12 for its pair with
 * lambda1; when both roots are usable, both become candidates. in = (g, d, lambda1, ...). */
static void rp3p_fallback_start(struct rp3p_problem *p, double lam[3])
{
    double root, mid, lo, hi, *fb = lam + RP3P_FALLBACK_INDEX;
    mid = rp3p_fallback_roots(p->gd, lam[0], &root);
    lo = mid - root;
    hi = mid + root;
    if (!isfinite(*fb) || !(*fb > 0)) {
        *fb = lo > 0 ? lo : hi;
        if (lo > 0 && hi > 0 && root > 0) rp3p_add_extra(p, lam, hi);
    } else { /* near-double root: keep it, add the root farther from it */
        const double cur = *fb;
        const double far = fabs(hi - cur) >= fabs(lo - cur) ? hi : lo;
        if (far > 0 && root > 0) rp3p_add_extra(p, lam, far);
    }
}

/* The start lambda of candidate j (a root of the eliminant, or a second candidate from
 * p->extra); 0 where the root gives none. */
static int rp3p_start(struct rp3p_problem *p, int j, double lam[3])
{
    const int other = 3 - RP3P_FALLBACK_INDEX; /* the factor given by the root */
    double in[RP3P_EQ12_SIZE], *fb = lam + RP3P_FALLBACK_INDEX;
    int i;
    if (j >= p->nroots) { /* a second candidate */
        for (i = 0; i < 3; ++i) lam[i] = p->extra[j - p->nroots][i];
        return 1;
    }
    if (!(p->roots[j] > 0) || !isfinite(p->roots[j])) return 0; /* (1/0 of the flip: inf) */
    for (i = 0; i < RP3P_GD_SIZE; ++i) in[RP3P_EQ12_GD + i] = p->gd[i];
    in[RP3P_BACK_SUBSTITUTION_IN_v] = p->roots[j];
    back_substitution(in, lam);
    if (!isfinite(lam[0]) || !(lam[0] > 0) || !isfinite(lam[other]) || !(lam[other] > 0))
        return 0;
    if (isfinite(*fb) && !(*fb > 0) && !p->twin[j]) {
        /* a negative factor that satisfies eq. 12 is a real but non-physical solution:
         * dropped (the fallback would restart Newton from a point that is none) */
        double side[RP3P_SIDE_SIZE];
        for (i = 0; i < RP3P_SIDE_SIZE; ++i) side[i] = p->side[i];
        for (i = 0; i < 3; ++i) side[RP3P_SIDE_LAM + i] = lam[i];
        if (rp3p_residual(side, p->w) <= RP3P_RESIDUAL_TOLERANCE) return 0;
    }
    if (!isfinite(*fb) || !(*fb > 0) || p->twin[j]) rp3p_fallback_start(p, lam);
    return 1;
}

/* After the mandatory Newton steps: the back-substitution of the fallback factor is
 * ill-conditioned where its denominator vanishes, so restart from the other two start values
 * and the better root of eq. 12 for the fallback factor, if that is better. Returns the
 * residual at lam (in holds lam). */
static double rp3p_restart(const struct rp3p_problem *p, double in[RP3P_SIDE_SIZE],
                           const double start[3], double lam[3], double res)
{
    double trial[RP3P_SIDE_SIZE];
    int i;
    for (i = 0; i < RP3P_SIDE_SIZE; ++i) trial[i] = in[i];
    for (i = 0; i < 3; ++i) trial[RP3P_SIDE_LAM + i] = start[i];
    trial[RP3P_SIDE_LAM + RP3P_FALLBACK_INDEX] = lam[RP3P_FALLBACK_INDEX];
    if (rp3p_better_fallback(p->gd, trial, p->w, res) < res) {
        for (i = 0; i < 3; ++i) lam[i] = in[RP3P_SIDE_LAM + i] = trial[RP3P_SIDE_LAM + i];
        res = rp3p_residual(in, p->w);
    }
    return res;
}

/* |step|_1 <= tol |lam|_1 */
static inline int rp3p_negligible(const double step[3], const double lam[3], double tol)
{
    return fabs(step[0]) + fabs(step[1]) + fabs(step[2]) <=
           tol * (fabs(lam[0]) + fabs(lam[1]) + fabs(lam[2]));
}

/* lam finite and positive, and no point (nearly) at the projection centre, where it is not
 * imaged (branch-free: also the lanes of the batch use it). */
static inline int rp3p_physical(const double lam[3])
{
    const double lo = lam[0] < lam[1] ? (lam[0] < lam[2] ? lam[0] : lam[2])
                                      : (lam[1] < lam[2] ? lam[1] : lam[2]);
    const double hi = lam[0] > lam[1] ? (lam[0] > lam[2] ? lam[0] : lam[2])
                                      : (lam[1] > lam[2] ? lam[1] : lam[2]);
    return rp3p_finite(lam, 3) & (lam[0] > 0) & (lam[1] > 0) & (lam[2] > 0) &
           (lo > RP3P_MIN_SCALE_RATIO * hi);
}

/* Stage polish: Newton on eq. 12 from the start lam (in place); near (a twin root or a
 * second candidate) also asks for a negligible step, since near a double root a small
 * residual hides a large error (the residual is quadratic in it there). Returns whether lam
 * is a solution: converged, finite, positive, no point (nearly) at the projection centre. */
static int rp3p_polish(const struct rp3p_problem *p, int near, double lam[3])
{
    double in[RP3P_SIDE_SIZE], start[3], step[RP3P_SIDE_NEWTON_STEP_OUT_SIZE], res = -1.0;
    int i, it, accepted = 0, settled = !near;
    for (i = 0; i < RP3P_SIDE_SIZE; ++i) in[i] = p->side[i];
    for (i = 0; i < 3; ++i) start[i] = lam[i];
    for (it = 0; it < RP3P_NEWTON_STEPS + RP3P_EXTRA_NEWTON_STEPS; ++it) {
        for (i = 0; i < 3; ++i) in[RP3P_SIDE_LAM + i] = lam[i];
        res = -1.0;
        if (it >= RP3P_NEWTON_STEPS) { /* further steps only while not converged */
            res = rp3p_residual(in, p->w);
            if (res <= RP3P_CONVERGED_TOLERANCE && settled) break;
            if (it == RP3P_NEWTON_STEPS) {
                res = rp3p_restart(p, in, start, lam, res);
                if (res <= RP3P_CONVERGED_TOLERANCE && settled) break;
            }
        }
        side_newton_step(in, step);
        if (rp3p_finite(step, 3))
            for (i = 0; i < 3; ++i) lam[i] -= step[i];
        if (near)
            settled = rp3p_negligible(step, lam, RP3P_STEP_TOLERANCE);
        else if (it == RP3P_NEWTON_STEPS - 1 &&
                 rp3p_negligible(step, lam, RP3P_ACCEPT_STEP_TOLERANCE)) {
            /* away from a double root Newton converges quadratically: after a step this
             * small the error is of the order of its square, below rounding */
            accepted = 1;
            break;
        }
        res = -1.0;
    }
    for (i = 0; i < 3; ++i) in[RP3P_SIDE_LAM + i] = lam[i];
    if (res < 0 && !accepted) res = rp3p_residual(in, p->w);
    return (accepted || res <= RP3P_RESIDUAL_TOLERANCE) && rp3p_physical(lam);
}

/* The triad of eq. 6 for lam (orthogonal by construction), kept only if its centres agree
 * (rp3p_backward): R^T of the alignment maps the object sides onto the camera sides exactly,
 * so R d_k = (I + E) D_k, and a large defect E means lambda that eq. 12 fixes poorly or a
 * near-degenerate object triangle (B^-1 large); one step does not make such an R a rotation,
 * and its centres agree whether it is one or not. */
static int rp3p_triad_pose(struct rp3p_problem *p, const double lam[3], double r[9],
                           double mean[3])
{
    const double *img = p->data + RP3P_SCALE_SYSTEM_IN_IMAGE;
    double cen[RP3P_POINT_CENTRES_OUT_SIZE], range[3];
    int i;
    if (!p->have_frame) { /* the object side of the triad, once per problem */
        rp3p_frame(p->obj, p->objframe);
        p->have_frame = 1;
    }
    for (i = 0; i < 3; ++i) /* |lambda_i v_i|^2 */
        range[i] =
            lam[i] * lam[i] * (img[2 * i] * img[2 * i] + img[2 * i + 1] * img[2 * i + 1] + 1.0);
    rp3p_triad(p->obj, p->objframe, img, lam, r, cen);
    return rp3p_backward(cen, range, mean) <= RP3P_BACKWARD_LIMIT * RP3P_BACKWARD_LIMIT;
}

/* Stage rotation: R and the centre for the solution lam by aligning the triangles of eq. 6
 * (derivations.alignment), made orthogonal by one Newton-Schulz step; the triad where the
 * aligned R is too far from a rotation. Returns 0 where neither gives a pose. */
static int rp3p_rotation(struct rp3p_problem *p, const double lam[3], double r[9], double mean[3])
{
    int i;
    for (i = 0; i < 3; ++i)
        p->ain[RP3P_ALIGNMENT_IN_LAM + i] = p->cin[RP3P_MEAN_CENTRE_IN_LAM + i] = lam[i];
    alignment(p->ain, r);
    if (rp3p_orthonormalise(r) <= RP3P_ORTHOGONALITY_TOLERANCE) {
        for (i = 0; i < 9; ++i) p->cin[RP3P_MEAN_CENTRE_IN_ROT + i] = r[i];
        mean_centre(p->cin, mean);
    } else if (!rp3p_triad_pose(p, lam, r, mean)) {
        return 0;
    }
    return rp3p_finite(r, 9) && rp3p_finite(mean, 3);
}

/* The solutions so far, normalised (lambda for unit object scale), by increasing lambda of
 * the caller's point 1; fit: the residual of eq. 12; tag: whose pose it is (the candidate of
 * rp3p_solve, the lane of the batch), written out once the set is final (rp3p_put). */
struct rp3p_solutions {
    double lam[4][3], size2[4], fit[4], inv2[4];
    int tag[4], count;
};

/* |J^-1|_F^2 of a row-major 3x3 J (straight-line: also the lanes of the batch use it). */
static inline double rp3p_adjugate_norm2(const double j[9])
{
    double adj[9], det, inv2 = 0.0;
    int i;
    for (i = 0; i < 3; ++i) {
        const double *r1 = j + 3 * ((i + 1) % 3), *r2 = j + 3 * ((i + 2) % 3);
        adj[3 * 0 + i] = r1[1] * r2[2] - r1[2] * r2[1];
        adj[3 * 1 + i] = r1[2] * r2[0] - r1[0] * r2[2];
        adj[3 * 2 + i] = r1[0] * r2[1] - r1[1] * r2[0];
    }
    det = j[0] * adj[0] + j[1] * adj[3] + j[2] * adj[6];
    for (i = 0; i < 9; ++i) inv2 += adj[i] * adj[i];
    return inv2 / (det * det);
}

/* |J(lam)^-1|_F^2 for the Jacobian of eq. 12 at lam (the same-root test, see same_root in
 * resection/solver.py): from the adjugate, whose columns are cross products of rows. */
static double rp3p_inverse_norm2(const struct rp3p_problem *p, const double lam[3])
{
    double in[RP3P_SIDE_SIZE], j[RP3P_SIDE_JACOBIAN_OUT_SIZE];
    int i;
    for (i = 0; i < RP3P_SIDE_SIZE; ++i) in[i] = p->side[i];
    for (i = 0; i < 3; ++i) in[RP3P_SIDE_LAM + i] = lam[i];
    side_jacobian(in, j);
    return rp3p_adjugate_norm2(j);
}

/* Whether two solutions gap2 = |a - b|^2 apart are one root, inv2 = |J(a)^-1|_F^2: within
 * 1 / (L |J(a)^-1|_F) of a root of the quadratic F it is the only one (Kantorovich; L the
 * Lipschitz constant of J, lip2 = L^2 / 4), or closer than RP3P_RESOLUTION units of rounding
 * amplified by |J(a)^-1|_F. */
static int rp3p_same_root(double gap2, double inv2, double lip2)
{
    return gap2 * 4.0 * lip2 * inv2 <= 1.0 ||
           gap2 <= RP3P_RESOLUTION * RP3P_RESOLUTION * DBL_EPSILON * DBL_EPSILON * inv2;
}

/* Solution from of s into slot to. */
static void rp3p_move(struct rp3p_solutions *s, int from, int to)
{
    int i;
    s->size2[to] = s->size2[from];
    s->fit[to] = s->fit[from];
    s->inv2[to] = s->inv2[from];
    s->tag[to] = s->tag[from];
    for (i = 0; i < 3; ++i) s->lam[to][i] = s->lam[from][i];
}

/* Removes solution pos of s (the later ones move up). */
static void rp3p_drop(struct rp3p_solutions *s, int pos)
{
    for (--s->count; pos < s->count; ++pos) rp3p_move(s, pos + 1, pos);
}

/* rp3p_collect, given the residual fit and inv2 = |J(lam)^-1|_F^2 at lam; tag: its pose. */
static void rp3p_keep(const struct rp3p_problem *p, const double lam[3], double inv2, double fit,
                      int tag, struct rp3p_solutions *s)
{
    const double size2 = lam[0] * lam[0] + lam[1] * lam[1] + lam[2] * lam[2];
    const int key = p->first;
    int i, pos;
    for (pos = 0; pos < s->count; ++pos) {
        const double g0 = s->lam[pos][0] - lam[0], g1 = s->lam[pos][1] - lam[1];
        const double g2 = s->lam[pos][2] - lam[2], gap2 = g0 * g0 + g1 * g1 + g2 * g2;
        if (gap2 <= 2.0 * RP3P_DUPLICATE_TOLERANCE * RP3P_DUPLICATE_TOLERANCE *
                        (size2 + s->size2[pos]) ||
            rp3p_same_root(gap2, s->inv2[pos], p->lip2) || rp3p_same_root(gap2, inv2, p->lip2)) {
            if (!(fit < s->fit[pos])) return;
            rp3p_drop(s, pos--); /* (and look at the next one, now at pos) */
        }
    }
    if (s->count == 4) return;
    for (pos = s->count; pos > 0 && s->lam[pos - 1][key] > lam[key]; --pos)
        rp3p_move(s, pos - 1, pos);
    s->size2[pos] = size2;
    s->fit[pos] = fit;
    s->inv2[pos] = inv2;
    s->tag[pos] = tag;
    for (i = 0; i < 3; ++i) s->lam[pos][i] = lam[i];
    ++s->count;
}

/* A kept solution's pose into the caller's slot: R, and the centre with the normalisation
 * undone. */
static void rp3p_put(const struct rp3p_problem *p, const double r[9], const double mean[3],
                     double rotation[3][3], double centre[3])
{
    int i, c;
    for (i = 0; i < 3; ++i) {
        centre[i] = p->centroid[i] + p->scale * mean[i];
        for (c = 0; c < 3; ++c) rotation[i][c] = r[3 * i + c];
    }
}

/* Stage collect: where lam is the same root as a solution already kept (|gap|^2 <= 2 tol^2
 * (|l|^2 + |l'|^2), or rp3p_same_root either way), the one with the smaller residual stays;
 * at most four; kept by increasing lambda of the caller's point 1 (rp3p_put writes their
 * poses once the set is final). */
static void rp3p_collect(const struct rp3p_problem *p, const double lam[3], int tag,
                         struct rp3p_solutions *s)
{
    double in[RP3P_SIDE_SIZE];
    int i;
    for (i = 0; i < RP3P_SIDE_SIZE; ++i) in[i] = p->side[i];
    for (i = 0; i < 3; ++i) in[RP3P_SIDE_LAM + i] = lam[i];
    rp3p_keep(p, lam, rp3p_inverse_norm2(p, lam), rp3p_residual(in, p->w), tag, s);
}

/* The order in which the solver takes the points (see canonical_order in resection/solver.py):
 * point 2 is the vertex opposite the longest object side, point 1 the farther of the other two
 * from it. perm[k] is the caller's index of the solver's point k. Sides from pre-scaled offsets
 * (no overflow at 1e200). */
static void rp3p_canonical_order(const double object[3][3], int perm[3])
{
    double big = 0.0, side[3], inv;
    int v, c, apex = 0, next, prev;
    for (v = 0; v < 3; ++v)
        for (c = 0; c < 3; ++c) big = fabs(object[v][c]) > big ? fabs(object[v][c]) : big;
    inv = big > 0 ? 1.0 / big : 1.0;
    for (v = 0; v < 3; ++v) { /* side[v]: opposite vertex v */
        const int a = (v + 1) % 3, b = (v + 2) % 3;
        side[v] = 0.0;
        for (c = 0; c < 3; ++c) {
            const double d = object[a][c] * inv - object[b][c] * inv;
            side[v] += d * d;
        }
    }
    for (v = 1; v < 3; ++v)
        if (side[v] > side[apex]) apex = v;
    next = (apex + 1) % 3;
    prev = (apex + 2) % 3;
    perm[0] = side[prev] >= side[next] ? next : prev; /* |X_next - X_apex| is side[prev] */
    perm[1] = apex;
    perm[2] = 3 - perm[0] - apex;
}

/* The problem in the canonical order: im, ob the points as the solver takes them. */
static void rp3p_reorder(const double image[3][2], const double object[3][3], double im[3][2],
                         double ob[3][3], int perm[3])
{
    int i, c;
    rp3p_canonical_order(object, perm);
    for (i = 0; i < 3; ++i) {
        for (c = 0; c < 2; ++c) im[i][c] = image[perm[i]][c];
        for (c = 0; c < 3; ++c) ob[i][c] = object[perm[i]][c];
    }
}

/* Stages normalise and candidates for the caller's problem, taken in the canonical order;
 * 0 where the input gives no solution. */
static int rp3p_prepare(const double image[3][2], const double object[3][3], double z,
                        struct rp3p_problem *p)
{
    double im[3][2], ob[3][3];
    rp3p_reorder(image, object, im, ob, p->perm);
    if (!rp3p_normalise((const double(*)[2])im, (const double(*)[3])ob, z, p)) return 0;
    p->first = p->perm[0] == 0 ? 0 : (p->perm[1] == 0 ? 1 : 2);
    rp3p_candidates(p);
    return 1;
}

/* The solver after rp3p_prepare: each candidate started, polished, posed and collected. */
static void rp3p_solve(struct rp3p_problem *p, struct rp3p_solutions *s,
                       double rotation[4][3][3], double centre[4][3])
{
    double r[8][9], mean[8][3]; /* the pose of each candidate (at most 4 roots + 4 second) */
    int j;
    for (j = 0; j < p->nroots + p->nextra; ++j) { /* (second candidates are appended) */
        const int near = j >= p->nroots || p->twin[j];
        double lam[3];
        if (!rp3p_start(p, j, lam) || !rp3p_polish(p, near, lam)) continue;
        /* two solutions close to one double root can both be missed by Newton from the twin
         * starts: from a converged near candidate also start at the second root along the
         * null direction of J (duplicates are dropped by rp3p_collect) */
        if (near && !(j >= p->nroots && p->second[j - p->nroots]) && p->nextra < 4 &&
            rp3p_second_root(p->side, lam, p->extra[p->nextra]))
            p->second[p->nextra++] = 1;
        if (rp3p_rotation(p, lam, r[j], mean[j])) rp3p_collect(p, lam, j, s);
    }
    for (j = 0; j < s->count; ++j)
        rp3p_put(p, r[s->tag[j]], mean[s->tag[j]], rotation[j], centre[j]);
}

/* The scale factors of the solutions s of problem p, in the caller's order of the points:
 * lambda for (x/z, y/z, -1) and a unit object scale -> input units. */
static void rp3p_scales(const struct rp3p_problem *p, const struct rp3p_solutions *s,
                        double scales[4][3])
{
    int i, j;
    for (j = 0; j < s->count; ++j)
        for (i = 0; i < 3; ++i) scales[j][p->perm[i]] = s->lam[j][i] * (p->scale * p->inv_z);
}

int resection_p3p(const double image[3][2], const double object[3][3], double camera_constant,
                  double rotation[4][3][3], double centre[4][3])
{
    return resection_p3p_scales(image, object, camera_constant, rotation, centre, NULL);
}

int resection_p3p_scales(const double image[3][2], const double object[3][3],
                         double camera_constant, double rotation[4][3][3], double centre[4][3],
                         double scales[4][3])
{
    struct rp3p_problem p;
    struct rp3p_solutions s; /* (only count: a slot is read once it is written) */
    s.count = 0;
    if (!rp3p_prepare(image, object, camera_constant, &p)) return 0;
    rp3p_solve(&p, &s, rotation, centre);
    if (scales != NULL) rp3p_scales(&p, &s, scales);
    return s.count;
}


/* ---- resection_p3p_batch: the common path of a block of problems in lanes ----
 * A block of problems is prepared side by side, one lane per problem (rp3p_prep_block); then
 * its roots are solved side by side, one lane per root of the eliminant, in as many rounds as
 * they need (rp3p_round): the start, one Newton step, the aligned rotation and what
 * rp3p_collect needs, by the generated *_lanes kernels and straight-line loops over the
 * lanes. A lane that needs more (the fallback factor, further Newton steps, the triad) hands
 * its problem to the single solver (rp3p_solve), as does a near-double root. The lanes repeat
 * the scalar stages operation for operation, so the solutions are the same bit for bit. */

#define RP3P_BLOCK (RP3P_LANES / 2) /* problems per block (most have 1-2 roots in lanes) */
#define RP3P_LANE(k, l) ((k) * RP3P_LANES + (l)) /* value k of lane l */
#define RP3P_FIN(x) (fabs(x) <= DBL_MAX)         /* isfinite as a compare (vectorises) */
/* A lane's flag as a double, 1 or 0: masks as wide as the values they select between, so
 * that the loops vectorise also with SSE2 (flags of another width there keep them scalar) */
#define RP3P_MASK(c) ((c) ? 1.0 : 0.0)

/* A block of problems side by side (rows of RP3P_LANES values, the kernels' layout). */
struct rp3p_prep {
    double src[15 * RP3P_LANES], z[RP3P_LANES];                   /* the caller's order */
    double im[6 * RP3P_LANES], ob[9 * RP3P_LANES];                 /* the canonical order */
    double perm[3 * RP3P_LANES];                                   /* rp3p_problem.perm */
    double obj[9 * RP3P_LANES], centroid[3 * RP3P_LANES], scale[RP3P_LANES], inv_z[RP3P_LANES];
    double data[RP3P_SCALE_SYSTEM_IN_SIZE * RP3P_LANES];
    double sides[RP3P_OBJECT_DUAL_BASIS_IN_SIZE * RP3P_LANES], mean[3 * RP3P_LANES];
    double dual[RP3P_OBJECT_DUAL_BASIS_OUT_SIZE * RP3P_LANES];
    double gd[RP3P_GD_SIZE * RP3P_LANES], e[RP3P_ELIMINANT_OUT_SIZE * RP3P_LANES];
    double w[3 * RP3P_LANES], lip2[RP3P_LANES]; /* rp3p_problem.w, .lip2 */
    double roots[4 * RP3P_LANES]; /* roots 2k, 2k+1 from the quadratic factor k */
    double ok[RP3P_LANES], pair[2 * RP3P_LANES]; /* 1 or 0: normalised; factor k has roots */
};

#if RP3P_OBJECT_DUAL_BASIS_OUT_SIZE != 9 || RP3P_ELIMINANT_OUT_SIZE != 5
#error "the prepared block no longer holds what the kernels of the preparation write"
#endif

/* The candidates of a block side by side: rows of RP3P_LANES values (structure of arrays,
 * the layout of the *_lanes kernels); ok: a solution so far, rare: for the single solver. */
struct rp3p_lanes {
    double eq12[RP3P_EQ12_SIZE * RP3P_LANES];       /* back_substitution: g, d, the root */
    double side[RP3P_SIDE_SIZE * RP3P_LANES];       /* eq. 11's form at lambda */
    double ain[RP3P_ALIGNMENT_IN_SIZE * RP3P_LANES];
    double cin[RP3P_MEAN_CENTRE_IN_SIZE * RP3P_LANES];
    double w[3 * RP3P_LANES], lam[3 * RP3P_LANES], step[3 * RP3P_LANES];
    double rot[RP3P_ALIGNMENT_OUT_SIZE * RP3P_LANES];
    double orth[RP3P_ORTHONORMALISATION_OUT_SIZE * RP3P_LANES];
    double mean[3 * RP3P_LANES], f[3 * RP3P_LANES], jac[RP3P_SIDE_JACOBIAN_OUT_SIZE * RP3P_LANES];
    double fit[RP3P_LANES], inv2[RP3P_LANES];
    double ok[RP3P_LANES], rare[RP3P_LANES]; /* 1 or 0 (see RP3P_MASK) */
};

#if RP3P_BACK_SUBSTITUTION_OUT_SIZE != 3 || RP3P_SIDE_NEWTON_STEP_OUT_SIZE != 3 ||            \
    RP3P_SIDE_RESIDUAL_OUT_SIZE != 3 || RP3P_MEAN_CENTRE_OUT_SIZE != 3 ||                    \
    RP3P_ORTHONORMALISATION_IN_SIZE != RP3P_ALIGNMENT_OUT_SIZE || RP3P_ALIGNMENT_OUT_SIZE != 9
#error "the lanes no longer hold what the kernels of the common path read and write"
#endif

/* The inputs the lanes do not compute (lambda and R are theirs): all the others. */
#if RP3P_SIDE_SIZE != RP3P_IMAGE_SIZE + 6 + 3 + 3 ||                                         \
    RP3P_ALIGNMENT_IN_SIZE != 9 + RP3P_IMAGE_SIZE + 3 ||                                      \
    RP3P_MEAN_CENTRE_IN_SIZE != 3 + RP3P_IMAGE_SIZE + 3 + 9
#error "a kernel of the lanes reads an input that rp3p_lanes_load does not copy"
#endif

/* Lane l: the root v of problem b of the prepared block q (what rp3p_prep_resume would
 * leave in its rp3p_problem, read from the block's lanes). Addressed from the lane's own
 * pointers, so that each value is at a constant offset: with int indices k * RP3P_LANES + l,
 * GCC computes and spills every index where this is inlined. */
static void rp3p_lanes_load(struct rp3p_lanes *s, const struct rp3p_prep *q, int b, double v,
                            int l)
{
    const double *img = q->data + RP3P_LANE(RP3P_SCALE_SYSTEM_IN_IMAGE, b), *gd = q->gd + b;
    const double *mean = q->mean + b, *w = q->w + b, *dual = q->dual + b;
    double *eq12 = s->eq12 + l, *side = s->side + l, *ain = s->ain + l, *cin = s->cin + l;
    int k;
    for (k = 0; k < RP3P_GD_SIZE; ++k) eq12[(RP3P_EQ12_GD + k) * RP3P_LANES] = gd[k * RP3P_LANES];
    eq12[RP3P_BACK_SUBSTITUTION_IN_v * RP3P_LANES] = v;
    for (k = 0; k < RP3P_IMAGE_SIZE; ++k) {
        const double x = img[k * RP3P_LANES];
        side[(RP3P_SIDE_RESIDUAL_IN_IMAGE + k) * RP3P_LANES] = x;
        ain[(RP3P_ALIGNMENT_IN_IMAGE + k) * RP3P_LANES] = x;
        cin[(RP3P_MEAN_CENTRE_IN_IMAGE + k) * RP3P_LANES] = x;
    }
    for (k = 0; k < 6; ++k) /* eq. 11's form: the image differences (rp3p_side_data) */
        side[(RP3P_SIDE_RESIDUAL_IN_SIDE + k) * RP3P_LANES] =
            img[k * RP3P_LANES] - img[(k + 2) % 6 * RP3P_LANES];
    for (k = 0; k < 3; ++k) {
        side[(RP3P_SIDE_RESIDUAL_IN_DIST + k) * RP3P_LANES] =
            gd[(RP3P_SCALE_SYSTEM_OUT_d12 + k) * RP3P_LANES];
        cin[(RP3P_MEAN_CENTRE_IN_MEAN + k) * RP3P_LANES] = mean[k * RP3P_LANES];
        s->w[l + k * RP3P_LANES] = w[k * RP3P_LANES];
    }
    for (k = 0; k < 9; ++k) ain[(RP3P_ALIGNMENT_IN_DUAL + k) * RP3P_LANES] = dual[k * RP3P_LANES];
}

/* Rows at .. at+2 of buf (a kernel input) = lambda of each lane. */
static void rp3p_lanes_set(double *buf, int at, const double *lam, int m)
{
    int k, l;
    for (k = 0; k < 3; ++k)
        for (l = 0; l < m; ++l) buf[RP3P_LANE(at + k, l)] = lam[RP3P_LANE(k, l)];
}

/* rp3p_start in lanes, for a root that is positive and finite and no twin: a start where
 * lambda1 and the factor from the root are; rare where the fallback factor is not. */
static void rp3p_lanes_start(struct rp3p_lanes *s, int m)
{
    const int other = 3 - RP3P_FALLBACK_INDEX;
    int l;
    back_substitution_lanes(s->eq12, s->lam, m);
    for (l = 0; l < m; ++l) {
        const double a = s->lam[RP3P_LANE(0, l)], b = s->lam[RP3P_LANE(other, l)];
        const double fb = s->lam[RP3P_LANE(RP3P_FALLBACK_INDEX, l)];
        s->ok[l] = RP3P_MASK(RP3P_FIN(a) & (a > 0) & RP3P_FIN(b) & (b > 0));
        s->rare[l] = RP3P_MASK((s->ok[l] != 0) & !(RP3P_FIN(fb) & (fb > 0)));
    }
}

/* rp3p_polish in lanes away from a double root: the mandatory Newton steps; rare where the
 * last one is not negligible (the further steps are the single solver's). */
static void rp3p_lanes_polish(struct rp3p_lanes *s, int m)
{
    int it, l, k;
    for (it = 0; it < RP3P_NEWTON_STEPS; ++it) {
        rp3p_lanes_set(s->side, RP3P_SIDE_LAM, s->lam, m);
        side_newton_step_lanes(s->side, s->step, m);
        for (l = 0; l < m; ++l) {
            const double a = s->step[RP3P_LANE(0, l)], b = s->step[RP3P_LANE(1, l)];
            const double c = s->step[RP3P_LANE(2, l)];
            const int fin = a * 0.0 + b * 0.0 + c * 0.0 == 0.0; /* (rp3p_finite) */
            for (k = 0; k < 3; ++k) {
                const double x = s->lam[RP3P_LANE(k, l)];
                s->lam[RP3P_LANE(k, l)] = fin ? x - s->step[RP3P_LANE(k, l)] : x;
            }
        }
    }
    for (l = 0; l < m; ++l) {
        double step[3], lam[3];
        for (k = 0; k < 3; ++k) {
            step[k] = s->step[RP3P_LANE(k, l)];
            lam[k] = s->lam[RP3P_LANE(k, l)];
        }
        s->rare[l] = RP3P_MASK((s->rare[l] != 0) | ((s->ok[l] != 0) &
                                                    !rp3p_negligible(step, lam,
                                                                     RP3P_ACCEPT_STEP_TOLERANCE)));
        s->ok[l] = RP3P_MASK((s->ok[l] != 0) & rp3p_physical(lam));
    }
}

/* rp3p_rotation in lanes: the aligned R, orthonormalised, and the mean centre; rare where R
 * is too far from a rotation (the triad is the single solver's). */
static void rp3p_lanes_rotation(struct rp3p_lanes *s, int m)
{
    int l, k;
    rp3p_lanes_set(s->ain, RP3P_ALIGNMENT_IN_LAM, s->lam, m);
    rp3p_lanes_set(s->cin, RP3P_MEAN_CENTRE_IN_LAM, s->lam, m);
    alignment_lanes(s->ain, s->rot, m);
    orthonormalisation_lanes(s->rot, s->orth, m);
    for (k = 0; k < 9; ++k)
        for (l = 0; l < m; ++l)
            s->cin[RP3P_LANE(RP3P_MEAN_CENTRE_IN_ROT + k, l)] =
                s->orth[RP3P_LANE(RP3P_ORTHONORMALISATION_OUT_ROT + k, l)];
    mean_centre_lanes(s->cin, s->mean, m);
    for (l = 0; l < m; ++l) {
        const double defect = s->orth[RP3P_LANE(RP3P_ORTHONORMALISATION_OUT_defect, l)];
        double z = 0.0; /* (rp3p_finite of R and the centre) */
        for (k = 0; k < 9; ++k) z += s->orth[RP3P_LANE(RP3P_ORTHONORMALISATION_OUT_ROT + k, l)] * 0.0;
        for (k = 0; k < 3; ++k) z += s->mean[RP3P_LANE(k, l)] * 0.0;
        s->rare[l] = RP3P_MASK((s->rare[l] != 0) |
                               ((s->ok[l] != 0) & !(defect <= RP3P_ORTHOGONALITY_TOLERANCE)));
        s->ok[l] = RP3P_MASK((s->ok[l] != 0) & (z == 0.0));
    }
}

/* What rp3p_collect computes, in lanes: the residual of eq. 12 and |J^-1|_F^2 at lambda. */
static void rp3p_lanes_fit(struct rp3p_lanes *s, int m)
{
    int l, k;
    rp3p_lanes_set(s->side, RP3P_SIDE_LAM, s->lam, m);
    side_residual_lanes(s->side, s->f, m);
    side_jacobian_lanes(s->side, s->jac, m);
    for (l = 0; l < m; ++l) {
        double j[RP3P_SIDE_JACOBIAN_OUT_SIZE];
        for (k = 0; k < RP3P_SIDE_JACOBIAN_OUT_SIZE; ++k) j[k] = s->jac[RP3P_LANE(k, l)];
        s->inv2[l] = rp3p_adjugate_norm2(j);
        s->fit[l] = rp3p_worst(s->f[RP3P_LANE(RP3P_SIDE_RESIDUAL_OUT_f12, l)],
                               s->f[RP3P_LANE(RP3P_SIDE_RESIDUAL_OUT_f23, l)],
                               s->f[RP3P_LANE(RP3P_SIDE_RESIDUAL_OUT_f31, l)],
                               s->w[RP3P_LANE(0, l)], s->w[RP3P_LANE(1, l)], s->w[RP3P_LANE(2, l)]);
    }
}

/* rp3p_collect of the lanes from .. to-1 of problem p, in order, into sol (empty), and the
 * poses of those kept; -1 (nothing written) if one of them is rare. */
static int rp3p_lanes_collect(const struct rp3p_lanes *s, const struct rp3p_problem *p,
                              int from, int to, double rotation[4][3][3], double centre[4][3],
                              struct rp3p_solutions *sol)
{
    int l, k, j;
    for (l = from; l < to; ++l)
        if (s->rare[l] != 0) return -1;
    for (l = from; l < to; ++l) {
        const double *at = s->lam + l; /* (constant offsets from here, see rp3p_lanes_load) */
        double lam[3];
        if (s->ok[l] == 0) continue;
        for (k = 0; k < 3; ++k) lam[k] = at[k * RP3P_LANES];
        rp3p_keep(p, lam, s->inv2[l], s->fit[l], l, sol);
    }
    for (j = 0; j < sol->count; ++j) {
        const double *mean = s->mean + sol->tag[j];
        const double *rot = s->orth + RP3P_LANE(RP3P_ORTHONORMALISATION_OUT_ROT, sol->tag[j]);
        double r[9], m[3];
        for (k = 0; k < 3; ++k) m[k] = mean[k * RP3P_LANES];
        for (k = 0; k < 9; ++k) r[k] = rot[k * RP3P_LANES];
        rp3p_put(p, r, m, rotation[j], centre[j]);
    }
    return sol->count;
}

/* Lanes of problem b of the prepared block q (p its rp3p_prep_store) from lane m on: its
 * roots that rp3p_start would take; -1 for a near-double root (the single solver's: the
 * twin starts and second roots). */
static int rp3p_lanes_add(struct rp3p_lanes *s, const struct rp3p_prep *q, int b,
                          const struct rp3p_problem *p, int m)
{
    int j;
    for (j = 0; j < p->nroots; ++j)
        if (p->twin[j]) return -1;
    for (j = 0; j < p->nroots; ++j)
        if (p->roots[j] > 0 && isfinite(p->roots[j])) rp3p_lanes_load(s, q, b, p->roots[j], m++);
    return m;
}

/* ---- the preparation of a block in lanes: problem b of the block in lane b ----
 * rp3p_prepare for up to RP3P_BLOCK problems side by side, operation for operation: the
 * canonical order and the normalisation by selects, scale_system, object_dual_basis and
 * eliminant as lane kernels, Ferrari's quartic with only the cube root or the arc cosine of
 * its resolvent outside the vector loops. The lanes of the roots read the block itself;
 * rp3p_prep_store keeps what the collection needs of each problem, and rp3p_prep_resume
 * leaves a problem as rp3p_prepare does where the single solver takes it. */

#define RP3P_SEL3(k, a, b, c) ((k) == 0.0 ? (a) : ((k) == 1.0 ? (b) : (c))) /* (a, b, c)[k] */

/* The caller's problems into rows: src row 2i + c is image coordinate c of point i, row
 * 6 + 3i + c object coordinate c of point i. */
static void rp3p_prep_load(struct rp3p_prep *q, const double (*image)[3][2],
                           const double (*object)[3][3], const double *z, int m)
{
    const double *im = &image[0][0][0], *ob = &object[0][0][0];
    int b, k;
    for (k = 0; k < 6; ++k)
        for (b = 0; b < m; ++b) q->src[RP3P_LANE(k, b)] = im[6 * b + k];
    for (k = 0; k < 9; ++k)
        for (b = 0; b < m; ++b) q->src[RP3P_LANE(6 + k, b)] = ob[9 * b + k];
    for (b = 0; b < m; ++b) q->z[b] = z[b];
}

/* rp3p_canonical_order and rp3p_reorder in lanes: im, ob in the canonical order. */
static void rp3p_prep_order(struct rp3p_prep *q, int m)
{
    int b, v, c, i;
    for (b = 0; b < m; ++b) {
        const double *o = q->src + RP3P_LANE(6, b); /* (coordinate c of point v at 3v + c) */
        double big = 0.0, side[3], inv, apex, next, prev, p0;
        for (v = 0; v < 9; ++v) big = fabs(o[v * RP3P_LANES]) > big ? fabs(o[v * RP3P_LANES]) : big;
        inv = 1.0 / big; /* (evaluated before the select, so that the loop vectorises) */
        inv = big > 0 ? inv : 1.0;
        for (v = 0; v < 3; ++v) { /* side[v]: opposite vertex v */
            side[v] = 0.0;
            for (c = 0; c < 3; ++c) {
                const double d = o[(3 * ((v + 1) % 3) + c) * RP3P_LANES] * inv -
                                 o[(3 * ((v + 2) % 3) + c) * RP3P_LANES] * inv;
                side[v] += d * d;
            }
        }
        apex = side[1] > side[0] ? 1.0 : 0.0;
        apex = side[2] > (apex == 1.0 ? side[1] : side[0]) ? 2.0 : apex;
        next = apex == 2.0 ? 0.0 : apex + 1.0;
        prev = apex == 0.0 ? 2.0 : apex - 1.0;
        p0 = RP3P_SEL3(prev, side[0], side[1], side[2]) >=
                     RP3P_SEL3(next, side[0], side[1], side[2])
                 ? next
                 : prev;
        q->perm[RP3P_LANE(0, b)] = p0;
        q->perm[RP3P_LANE(1, b)] = apex;
        q->perm[RP3P_LANE(2, b)] = 3.0 - p0 - apex;
        for (i = 0; i < 3; ++i) {
            const double k = q->perm[RP3P_LANE(i, b)], *s = q->src + b;
            for (c = 0; c < 2; ++c)
                q->im[RP3P_LANE(2 * i + c, b)] = RP3P_SEL3(
                    k, s[c * RP3P_LANES], s[(2 + c) * RP3P_LANES], s[(4 + c) * RP3P_LANES]);
            for (c = 0; c < 3; ++c)
                q->ob[RP3P_LANE(3 * i + c, b)] = RP3P_SEL3(
                    k, o[c * RP3P_LANES], o[(3 + c) * RP3P_LANES], o[(6 + c) * RP3P_LANES]);
        }
    }
}

/* The differences of eq. 7, the object sides of the alignment (B^-1 by object_dual_basis)
 * and the mean object point of rp3p_normalise, in lanes. */
static void rp3p_prep_sides(struct rp3p_prep *q, int m)
{
    int b, i, c;
    for (b = 0; b < m; ++b)
        for (c = 0; c < 3; ++c) {
            const double *obj = q->obj + RP3P_LANE(c, b); /* (coordinate c of point i at 3i) */
            for (i = 0; i < 3; ++i)
                q->data[RP3P_LANE(RP3P_SCALE_SYSTEM_IN_DIFFS + 3 * i + c, b)] =
                    obj[3 * i * RP3P_LANES] - obj[3 * ((i + 1) % 3) * RP3P_LANES];
            q->sides[RP3P_LANE(RP3P_OBJECT_DUAL_BASIS_IN_X12 + c, b)] =
                q->data[RP3P_LANE(RP3P_SCALE_SYSTEM_IN_X12 + c, b)];
            q->sides[RP3P_LANE(RP3P_OBJECT_DUAL_BASIS_IN_X31 + c, b)] =
                q->data[RP3P_LANE(RP3P_SCALE_SYSTEM_IN_X31 + c, b)];
            q->mean[RP3P_LANE(c, b)] =
                (obj[0] + obj[3 * RP3P_LANES] + obj[6 * RP3P_LANES]) * (1.0 / 3.0);
        }
    object_dual_basis_lanes(q->sides, q->dual, m);
}

/* rp3p_normalise in lanes (the checks as masks: ok). */
static void rp3p_prep_normalise(struct rp3p_prep *q, int m)
{
    int b, i, c;
    for (b = 0; b < m; ++b) {
        double fin = 0.0, big = 0.0, inv;
        for (i = 0; i < 6; ++i) fin += q->im[RP3P_LANE(i, b)] * 0.0;
        for (i = 0; i < 9; ++i) fin += q->ob[RP3P_LANE(i, b)] * 0.0;
        for (c = 0; c < 3; ++c) {
            double cen = 0.0;
            for (i = 0; i < 3; ++i) cen += q->ob[RP3P_LANE(3 * i + c, b)] * (1.0 / 3.0);
            q->centroid[RP3P_LANE(c, b)] = cen;
        }
        for (i = 0; i < 3; ++i)
            for (c = 0; c < 3; ++c) {
                const double a =
                    fabs(q->ob[RP3P_LANE(3 * i + c, b)] - q->centroid[RP3P_LANE(c, b)]);
                big = a > big ? a : big;
            }
        q->ok[b] =
            RP3P_MASK((q->z[b] > 0) & RP3P_FIN(q->z[b]) & (fin == 0.0) & (big > 0) & RP3P_FIN(big));
        q->scale[b] = big;
        inv = 1.0 / big;
        q->inv_z[b] = 1.0 / q->z[b];
        for (i = 0; i < 6; ++i)
            q->data[RP3P_LANE(RP3P_SCALE_SYSTEM_IN_IMAGE + i, b)] =
                q->im[RP3P_LANE(i, b)] * q->inv_z[b];
        q->data[RP3P_LANE(RP3P_SCALE_SYSTEM_IN_z, b)] = 1.0;
        for (i = 0; i < 9; ++i)
            q->obj[RP3P_LANE(i, b)] =
                (q->ob[RP3P_LANE(i, b)] - q->centroid[RP3P_LANE(i % 3, b)]) * inv;
    }
    rp3p_prep_sides(q, m);
}

/* w = 1 / d and lip2 of rp3p_side_data, in lanes. */
static void rp3p_prep_side_data(struct rp3p_prep *q, int m)
{
    int b, i;
    for (b = 0; b < m; ++b) {
        const double *img = q->data + RP3P_LANE(RP3P_SCALE_SYSTEM_IN_IMAGE, b);
        double lip2 = 0.0;
        for (i = 0; i < 3; ++i) {
            const int k = (i + 1) % 3;
            const double xi = img[2 * i * RP3P_LANES], yi = img[(2 * i + 1) * RP3P_LANES];
            const double xk = img[2 * k * RP3P_LANES], yk = img[(2 * k + 1) * RP3P_LANES];
            const double si = xi * xi + yi * yi + 1.0, sk = xk * xk + yk * yk + 1.0;
            const double t = sqrt(si) + sqrt(sk);
            lip2 += t * t * (si + sk);
            q->w[RP3P_LANE(i, b)] = 1.0 / q->gd[RP3P_LANE(RP3P_SCALE_SYSTEM_OUT_d12 + i, b)];
        }
        q->lip2[b] = lip2;
    }
}

/* Ferrari's method in lanes: the depressed quartic u^4 + p u^2 + q u + r in u = root + b / 4,
 * its resolvent cubic (coefficients cc, cd after p), m its largest root, s2 = sqrt(2 m),
 * t (rp3p_quartic_roots); use: 0 no roots, 1 roots, 2 roots of the flipped polynomial. */
struct rp3p_ferrari {
    double b[RP3P_LANES], p[RP3P_LANES], q[RP3P_LANES], r[RP3P_LANES], cc[RP3P_LANES];
    double cd[RP3P_LANES], m[RP3P_LANES], s2[RP3P_LANES], t[RP3P_LANES];
    double use[RP3P_LANES];
};

/* rp3p_cubic_largest_root in lanes, (b, c, d) = (p, cc, cd) -> m: the cube root or the arc
 * cosine (the library calls of the single solver) in a loop of their own. */
static void rp3p_prep_cubic(struct rp3p_ferrari *f, int m)
{
    double p[RP3P_LANES], q[RP3P_LANES], big[RP3P_LANES], rho[RP3P_LANES], ca[RP3P_LANES];
    double one[RP3P_LANES]; /* disc > 0: one real root, Cardano (1 or 0) */
    int l;
    for (l = 0; l < m; ++l) {
        const double b = f->p[l], c = f->cc[l], d = f->cd[l];
        double disc, r, a;
        p[l] = c - b * b * (1.0 / 3.0);
        q[l] = (b * b * (2.0 / 27.0) - c * (1.0 / 3.0)) * b + d;
        disc = 0.25 * q[l] * q[l] + p[l] * p[l] * p[l] * (1.0 / 27.0);
        one[l] = RP3P_MASK(disc > 0);
        big[l] = -0.5 * q[l] - copysign(sqrt(disc > 0 ? disc : 0.0), q[l]);
        r = sqrt(p[l] < 0 ? p[l] * (-1.0 / 3.0) : 0.0);
        a = -0.5 * q[l] / (r * r * r);
        a = r > 0 ? a : 0.0;
        ca[l] = a > 1.0 ? 1.0 : (a < -1.0 ? -1.0 : a);
        rho[l] = r;
    }
    for (l = 0; l < m; ++l)
        f->m[l] = one[l] != 0 ? cbrt(big[l]) : cos(acos(ca[l]) * (1.0 / 3.0));
    for (l = 0; l < m; ++l) {
        const double w = f->m[l], cardano = w - p[l] / (3.0 * w);
        f->m[l] =
            (one[l] != 0 ? (w != 0 ? cardano : 0.0) : 2.0 * rho[l] * w) - f->p[l] * (1.0 / 3.0);
    }
}

/* The quadratic factor k (sg = -1, +1) of Ferrari's quartic in lanes: its two roots where
 * they are real or near-real (pair), inverted for a flipped polynomial. */
static void rp3p_prep_factor(struct rp3p_prep *restrict q, struct rp3p_ferrari *restrict f,
                             int k, int m)
{
    const double sg = k ? 1.0 : -1.0;
    int l;
    for (l = 0; l < m; ++l) {
        const double b = f->b[l], bq = sg * f->s2[l], cq = 0.5 * f->p[l] + f->m[l] - sg * f->t[l];
        const double disc = bq * bq - 4.0 * cq, sd = sqrt(fabs(disc));
        const double y1 = -0.5 * (bq + copysign(sd, bq)), ratio = cq / y1;
        const double y2 = y1 != 0 ? ratio : -0.5 * (bq - copysign(sd, bq));
        const double r0 = disc >= 0 ? y1 - 0.25 * b : -0.5 * bq - 0.5 * sd - 0.25 * b;
        const double r1 = disc >= 0 ? y2 - 0.25 * b : -0.5 * bq + 0.5 * sd - 0.25 * b;
        const double i0 = 1.0 / r0, i1 = 1.0 / r1;
        const int flip = f->use[l] > 1;
        const int near = 0.5 * sd <= RP3P_NEAR_REAL * (1.0 + fabs(0.5 * bq));
        q->pair[RP3P_LANE(k, l)] = RP3P_MASK((f->use[l] != 0) & ((disc >= 0) | near));
        q->roots[RP3P_LANE(2 * k, l)] = flip ? i0 : r0;
        q->roots[RP3P_LANE(2 * k + 1, l)] = flip ? i1 : r1;
    }
}

/* rp3p_quartic_roots in lanes on the eliminants e of the block. */
static void rp3p_prep_quartic(struct rp3p_prep *q, int m)
{
    struct rp3p_ferrari f;
    int l;
    for (l = 0; l < m; ++l) {
        const double *e = q->e + l;
        const int flip = fabs(e[4 * RP3P_LANES]) > fabs(e[0]);
        const double fin = e[0] * 0.0 + e[RP3P_LANES] * 0.0 + e[2 * RP3P_LANES] * 0.0 +
                           e[3 * RP3P_LANES] * 0.0 + e[4 * RP3P_LANES] * 0.0;
        const double k0 = flip ? e[4 * RP3P_LANES] : e[0], k4 = flip ? e[0] : e[4 * RP3P_LANES];
        const double k1 = flip ? e[3 * RP3P_LANES] : e[RP3P_LANES];
        const double k3 = flip ? e[RP3P_LANES] : e[3 * RP3P_LANES], inv = 1.0 / k0;
        const double c = e[2 * RP3P_LANES] * inv, d = k3 * inv, b = k1 * inv, bb = b * b;
        f.b[l] = b;
        f.use[l] = (fin == 0.0) & (k0 != 0) ? (flip ? 2.0 : 1.0) : 0.0;
        f.p[l] = c - 0.375 * bb;
        f.q[l] = (0.125 * bb - 0.5 * c) * b + d;
        f.r[l] = ((-0.01171875 * bb + 0.0625 * c) * b - 0.25 * d) * b + k4 * inv;
        f.cc[l] = 0.25 * f.p[l] * f.p[l] - f.r[l];
        f.cd[l] = -0.125 * f.q[l] * f.q[l];
    }
    rp3p_prep_cubic(&f, m);
    for (l = 0; l < m; ++l) {
        const double x = f.m[l] > 0 ? f.m[l] : 0.0, h = x + 0.5 * f.p[l], u = h * h - f.r[l];
        f.m[l] = x;
        f.s2[l] = sqrt(2.0 * x);
        f.t[l] = copysign(sqrt(u > 0 ? u : 0.0), f.q[l]);
    }
    rp3p_prep_factor(q, &f, 0, m);
    rp3p_prep_factor(q, &f, 1, m);
}

/* What the round reads of problem b of the prepared block outside its lanes, into p: the
 * roots and twins (rp3p_lanes_add), the order and lip2 (rp3p_keep), the normalisation
 * (rp3p_put, rp3p_scales); 0 where it has no solution to look for. rp3p_prep_resume adds the
 * rest where the single solver takes the problem. */
static int rp3p_prep_store(const struct rp3p_prep *q, int b, struct rp3p_problem *p)
{
    const double *perm = q->perm + b, *centroid = q->centroid + b, *roots = q->roots + b;
    int i, k;
    if (q->ok[b] == 0) return 0;
    for (i = 0; i < 3; ++i) {
        p->perm[i] = (int)perm[i * RP3P_LANES];
        p->centroid[i] = centroid[i * RP3P_LANES];
    }
    p->first = p->perm[0] == 0 ? 0 : (p->perm[1] == 0 ? 1 : 2);
    p->scale = q->scale[b];
    p->inv_z = q->inv_z[b];
    p->lip2 = q->lip2[b];
    p->nroots = 0;
    for (k = 0; k < 2; ++k)
        if (q->pair[RP3P_LANE(k, b)] != 0)
            for (i = 0; i < 2; ++i) p->roots[p->nroots++] = roots[(2 * k + i) * RP3P_LANES];
    rp3p_twins(p);
    return 1;
}

/* Problem b of the prepared block, after rp3p_prep_store, left in p as rp3p_prepare leaves
 * it (for rp3p_solve). */
static void rp3p_prep_resume(const struct rp3p_prep *q, int b, struct rp3p_problem *p)
{
    int i, c, k;
    for (i = 0; i < 3; ++i) {
        p->cin[RP3P_MEAN_CENTRE_IN_MEAN + i] = q->mean[RP3P_LANE(i, b)];
        for (c = 0; c < 3; ++c) p->obj[i][c] = q->obj[RP3P_LANE(3 * i + c, b)];
    }
    for (k = 0; k < RP3P_SCALE_SYSTEM_IN_SIZE; ++k) p->data[k] = q->data[RP3P_LANE(k, b)];
    for (k = 0; k < RP3P_GD_SIZE; ++k) p->gd[k] = q->gd[RP3P_LANE(k, b)];
    for (k = 0; k < 9; ++k) p->ain[RP3P_ALIGNMENT_IN_DUAL + k] = q->dual[RP3P_LANE(k, b)];
    for (k = 0; k < RP3P_IMAGE_SIZE; ++k)
        p->ain[RP3P_ALIGNMENT_IN_IMAGE + k] = p->cin[RP3P_MEAN_CENTRE_IN_IMAGE + k] =
            p->data[RP3P_SCALE_SYSTEM_IN_IMAGE + k];
    p->have_frame = 0;
    for (i = 0; i < 3; ++i) { /* rp3p_side_data, w from the block */
        p->w[i] = q->w[RP3P_LANE(i, b)];
        p->side[RP3P_SIDE_RESIDUAL_IN_DIST + i] = p->gd[RP3P_SCALE_SYSTEM_OUT_d12 + i];
        for (c = 0; c < 2; ++c)
            p->side[RP3P_SIDE_RESIDUAL_IN_SIDE + 2 * i + c] =
                p->data[RP3P_SCALE_SYSTEM_IN_IMAGE + 2 * i + c] -
                p->data[RP3P_SCALE_SYSTEM_IN_IMAGE + 2 * ((i + 1) % 3) + c];
    }
    for (k = 0; k < RP3P_IMAGE_SIZE; ++k)
        p->side[RP3P_SIDE_RESIDUAL_IN_IMAGE + k] = p->data[RP3P_SCALE_SYSTEM_IN_IMAGE + k];
}

/* rp3p_prepare for the first m problems of the arrays, in lanes, into q; p[b]: what
 * rp3p_prep_store keeps of problem b, ready[b]: it has a solution to look for. */
static void rp3p_prep_block(struct rp3p_prep *q, struct rp3p_problem *p, int *ready,
                            const double (*image)[3][2], const double (*object)[3][3],
                            const double *z, int m)
{
    int b;
    /* (as rp3p_prep_normalise will: GCC cannot tell that its loop writes what kernels read) */
    q->data[RP3P_LANE(RP3P_SCALE_SYSTEM_IN_z, 0)] = 1.0;
    rp3p_prep_load(q, image, object, z, m);
    rp3p_prep_order(q, m);
    rp3p_prep_normalise(q, m);
    scale_system_lanes(q->data, q->gd, m);
    rp3p_prep_side_data(q, m);
    eliminant_lanes(q->gd, q->e, m);
    rp3p_prep_quartic(q, m);
    for (b = 0; b < m; ++b) ready[b] = rp3p_prep_store(q, b, &p[b]);
}

/* The caller's outputs from the first problem of a block on (scales: NULL or lambda). */
struct rp3p_out {
    double (*rotation)[4][3][3];
    double (*centre)[4][3];
    double (*scales)[4][3];
    int *count;
};

/* The problems from .. to-1 of a prepared block, as many as fill the lanes, solved: returns
 * the first one left. */
static int rp3p_round(const struct rp3p_prep *q, struct rp3p_problem *p, const int *ready,
                      int from, int to, const struct rp3p_out *out)
{
    struct rp3p_lanes s;
    int first[RP3P_BLOCK + 1], alone[RP3P_BLOCK], b, m = 0, added, end;
    for (b = from; b < to && m + 4 <= RP3P_LANES; ++b) {
        first[b] = m;
        alone[b] = 0;
        if (!ready[b]) continue;
        added = rp3p_lanes_add(&s, q, b, &p[b], m);
        alone[b] = added < 0;
        m = added < 0 ? m : added;
    }
    first[end = b] = m;
    rp3p_lanes_start(&s, m);
    rp3p_lanes_polish(&s, m);
    rp3p_lanes_rotation(&s, m);
    rp3p_lanes_fit(&s, m);
    for (b = from; b < end; ++b) {
        struct rp3p_solutions sol; /* (only count: a slot is read once it is written) */
        int k = first[b] == first[b + 1] && !alone[b] ? 0 : -1; /* (no lanes: no solution) */
        sol.count = 0;
        if (!alone[b] && k < 0)
            k = rp3p_lanes_collect(&s, &p[b], first[b], first[b + 1], out->rotation[b],
                                   out->centre[b], &sol);
        if (k < 0) { /* resection_p3p, from the problem prepared already */
            rp3p_prep_resume(q, b, &p[b]);
            rp3p_solve(&p[b], &sol, out->rotation[b], out->centre[b]);
            k = sol.count;
        }
        if (out->scales != NULL) rp3p_scales(&p[b], &sol, out->scales[b]);
        out->count[b] = k;
    }
    return end;
}

/* The first RP3P_BLOCK problems of the arrays (all of them if fewer): returns how many. */
static long rp3p_block(long n, const double (*image)[3][2], const double (*object)[3][3],
                       const double *z, const struct rp3p_out *out)
{
    struct rp3p_prep q;
    struct rp3p_problem p[RP3P_BLOCK];
    int ready[RP3P_BLOCK], b, m = n < RP3P_BLOCK ? (int)n : RP3P_BLOCK;
    rp3p_prep_block(&q, p, ready, image, object, z, m);
    for (b = 0; b < m;) b = rp3p_round(&q, p, ready, b, m, out);
    return m;
}

int resection_p3p_batch(long n, const double (*image)[3][2], const double (*object)[3][3],
                        const double *camera_constant, double (*rotation)[4][3][3],
                        double (*centre)[4][3], int *count)
{
    return resection_p3p_batch_scales(n, image, object, camera_constant, rotation, centre,
                                      NULL, count);
}

int resection_p3p_batch_scales(long n, const double (*image)[3][2],
                               const double (*object)[3][3], const double *camera_constant,
                               double (*rotation)[4][3][3], double (*centre)[4][3],
                               double (*scales)[4][3], int *count)
{
    long i = 0;
    if (n < 0) return -1;
    while (i < n) {
        const struct rp3p_out out = {rotation + i, centre + i, scales ? scales + i : NULL,
                                     count + i};
        i += rp3p_block(n - i, image + i, object + i, camera_constant + i, &out);
    }
    return 0;
}
