"""Real and positive solutions of eq. 12, exact and numeric, and the danger cylinder.

With three points every solution with λ1, λ2, λ3 > 0 is a valid pose (points in front of the
camera); with more points the right one is picked by reprojection (``resection``).

* :func:`positive_solutions` — exact: real roots of the eliminant isolated in rational
  intervals (sympy), λ2, λ3 from the lex basis (shape form, polynomials in λ1 — or in a
  separating w = λ1 + kλ2 + k²λ3, :func:`parametrise`), signs decided on refined intervals where
  those polynomials have no root;
* :func:`positive_solutions_mpmath` — the same count from ``mpmath.polyroots`` at 50 digits;
* :func:`vertical_configuration` — an exact instance: object points in the plane Z = 0,
  projection centre (X0, Y0, h), R = I, camera constant 1 (x_i = (X_i − X0)/h, …);
* :func:`count_map` — number of positive solutions as the centre moves over a plane above a
  fixed triangle (numeric, for the figure); :func:`danger_circle` — the trace of the danger
  cylinder (circumcircle of the triangle, perpendicular to its plane) on that plane.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from fractions import Fraction
from functools import cache

import mpmath
import numpy as np
import sympy as sp

from derivations.elimination import eliminant, groebner, systems
from derivations.elimination.common import primitive_in

L1, L2, L3 = systems.LAMBDAS


#: Separating variable w = λ1 + k·λ2 + k²·λ3 (k = 0 unless λ1 does not separate the solutions).
W = sp.Symbol("w")


@dataclass(frozen=True)
class Parametrisation:
    """The solutions as w ↦ (λ1, λ2, λ3)(w) over the roots of an eliminant in w.

    w = λ1 + k·λ2 + k²·λ3.
    """

    k: int
    eliminant: sp.Poly  # primitive, in w, with multiplicities
    lam: tuple[sp.Poly, sp.Poly, sp.Poly]  # λ1, λ2, λ3 as polynomials in w over QQ


def parametrise(values: dict[sp.Symbol, sp.Rational]) -> Parametrisation:
    """Shape-lemma parametrisation of the solutions of the derived eq. 12 on one instance.

    Normally w = λ1. Where two distinct solutions share λ1 (a symmetric configuration) λ1
    does not separate them and the lex basis is not of shape form; then w = λ1 + k·λ2 + k²·λ3
    for the first k = 1, 2, … that separates. Where two solutions merge (a double root, e.g. on
    the danger cylinder) the ideal is not radical; adding the square-free part of the
    eliminant gives the radical, whose basis has shape form.
    """
    system = systems.instance_system(values)
    for k in range(8):
        sys_k = tuple(sp.expand(f.xreplace({L1: W - k * L2 - k * k * L3})) for f in system)
        lams = (W, L2, L3)
        basis = groebner.lex_basis(sys_k, lams)
        elim = next(g for g in basis.exprs if g.free_symbols <= {W})
        try:
            shp = groebner.shape(basis.exprs, lams)
        except ValueError:
            try:
                radical = groebner.lex_basis((*sys_k, sp.sqf_part(elim)), lams)
                shp = groebner.shape(radical.exprs, lams)
            except ValueError:
                continue
        l2 = sp.Poly(shp.lam2, W, domain="QQ")
        l3 = sp.Poly(shp.lam3, W, domain="QQ")
        l1 = sp.Poly(W, W, domain="QQ") - k * l2 - k * k * l3
        return Parametrisation(k, primitive_in(elim, W)[1], (l1, l2, l3))
    raise RuntimeError("parametrise: no separating w = λ1 + k λ2 + k² λ3 with k < 8")


@dataclass(frozen=True)
class Solutions:
    """Positive solutions of one exact instance."""

    parametrisation: Parametrisation
    positive: int  # distinct solutions with λ1, λ2, λ3 > 0
    multiplicities: tuple[int, ...]  # as roots of the eliminant in w (w = λ1 when k = 0)
    approx: tuple[tuple[float, float, float], ...]  # the positive solutions, rounded


def _sign_on(poly: sp.Poly, lo: sp.Rational, hi: sp.Rational) -> int | None:
    """Sign of ``poly`` on [lo, hi], or None if it has a root there (refine further)."""
    if poly.is_zero:
        return 0
    if poly.count_roots(lo, hi) > 0:
        return None
    return int(sp.sign(poly.eval((lo + hi) / 2)))


def positive_solutions(values: dict[sp.Symbol, sp.Rational]) -> Solutions:
    """Exact count of the positive solutions of the derived eq. 12 on one instance.

    Real roots of the eliminant in w are isolated in rational intervals and refined until
    λ1(w), λ2(w), λ3(w) have no root in the interval; their signs there are exact.
    """
    par = parametrise(values)
    count, mults, approx = 0, [], []
    for factor, mult in sp.factor_list(par.eliminant.as_expr())[1]:
        f = sp.Poly(factor, W)
        for (lo, hi), _ in f.intervals():
            lo, hi = sp.Rational(lo), sp.Rational(hi)
            if hi <= 0:  # λ > 0 and k >= 0 give w > 0
                continue
            while True:
                signs = [_sign_on(p, lo, hi) for p in par.lam]
                if None not in signs:
                    break
                lo, hi = f.refine_root(lo, hi, eps=(hi - lo) / 16)
            if all(s_ == 1 for s_ in signs):
                count += 1
                mults.append(mult)
                root = sp.Float((lo + hi) / 2, 30)
                approx.append(tuple(float(p.eval(root)) for p in par.lam))
    return Solutions(par, count, tuple(mults), tuple(approx))


def positive_solutions_mpmath(values: dict[sp.Symbol, sp.Rational], dps: int = 50) -> int:
    """Independent count: ``mpmath.polyroots`` at ``dps`` digits on the eliminant in w."""
    par = parametrise(values)

    def mp(c):
        c = sp.Rational(c)
        return mpmath.mpf(c.p) / c.q

    with mpmath.workdps(dps):
        roots = mpmath.polyroots(
            [mp(c) for c in par.eliminant.all_coeffs()], maxsteps=400, extraprec=4 * dps
        )
        tol = mpmath.mpf(10) ** (-dps // 3)
        found = []
        for r in roots:
            if abs(mpmath.im(r)) > tol * max(1, abs(r)):
                continue
            x = mpmath.re(r)
            if any(abs(x - y) <= tol * max(1, abs(x)) for y in found):
                continue  # a multiple root counts once
            lam = [mpmath.polyval([mp(c) for c in p.all_coeffs()], x) for p in par.lam]
            if all(v > 0 for v in lam):
                found.append(x)
        return len(found)


# --- configurations over a fixed triangle --------------------------------------------------

#: A triangle in Z = 0 with rational vertices on the circle x² + y² = 25.
TRIANGLE = ((Fraction(5), Fraction(0)), (Fraction(-3), Fraction(4)), (Fraction(0), Fraction(-5)))


def vertical_configuration(centre, triangle=TRIANGLE):
    """(image, objects, camera_constant) of an exact instance: R = I, z = 1, points in Z = 0."""
    x0, y0, h = (Fraction(c) for c in centre)
    if h <= 0:
        raise ValueError("centre: height must be positive")
    objects = tuple((Fraction(px), Fraction(py), Fraction(0)) for px, py in triangle)
    image = tuple(((px - x0) / h, (py - y0) / h) for px, py, _ in objects)
    return image, objects, Fraction(1)


def instance(centre, triangle=TRIANGLE) -> dict[sp.Symbol, sp.Rational]:
    """:func:`systems.instance_values` of :func:`vertical_configuration`."""
    return systems.instance_values(*vertical_configuration(centre, triangle))


def danger_circle(triangle=TRIANGLE) -> tuple[tuple[float, float], float]:
    """Centre and radius of the circumcircle: the danger cylinder's trace on any plane Z = h."""
    (ax, ay), (bx, by), (cx, cy) = ((float(p), float(q)) for p, q in triangle)
    d = 2 * (ax * (by - cy) + bx * (cy - ay) + cx * (ay - by))
    ux = (
        (ax**2 + ay**2) * (by - cy) + (bx**2 + by**2) * (cy - ay) + (cx**2 + cy**2) * (ay - by)
    ) / d
    uy = (
        (ax**2 + ay**2) * (cx - bx) + (bx**2 + by**2) * (ax - cx) + (cx**2 + cy**2) * (bx - ax)
    ) / d
    return (ux, uy), float(np.hypot(ax - ux, ay - uy))


@cache
def cosine_numeric() -> tuple[Callable, Callable]:
    """Grunert's cosine system (:func:`systems.cosine_system`, i.e. the derived
    :func:`derivations.scale_factors.cosine_form` with q_ij = d_ij²) and its Jacobian in
    (s1, s2, s3) (``sympy.Matrix.jacobian``), lambdified once.

    Both are called as ``f((s1, s2, s3), (cos γ12, cos γ23, cos γ31), (q12, q23, q31))`` and
    return nested lists (plain arithmetic: exact for Fraction arguments).
    """
    system = sp.Matrix(systems.cosine_system())
    s = [systems.S[i] for i in (1, 2, 3)]
    args = (s, [systems.COS[p] for p in systems.Q], list(systems.Q.values()))
    residual = sp.lambdify(args, list(system), "numpy")
    jacobian = sp.lambdify(args, system.jacobian(s).tolist(), "numpy")
    return residual, jacobian


def _residual(s: np.ndarray, cos, q: np.ndarray) -> np.ndarray:
    return np.array(cosine_numeric()[0](s, cos, q), dtype=float)


def _polish(s: np.ndarray, cos, dist, steps: int = 30) -> np.ndarray | None:
    """Newton on the cosine system from ``s``; None unless it converges to a solution."""
    q = np.array(dist) ** 2
    jacobian = cosine_numeric()[1]
    for _ in range(steps):
        f = _residual(s, cos, q)
        if np.all(np.abs(f) < 1e-12 * q.max()):
            return s
        j = np.array(jacobian(s, cos, q), dtype=float)
        try:
            s = s - np.linalg.solve(j, f)
        except np.linalg.LinAlgError:
            break
    return s if np.all(np.abs(_residual(s, cos, q)) < 1e-9 * q.max()) else None


def count_map(xs: np.ndarray, ys: np.ndarray, h: float, triangle=TRIANGLE) -> np.ndarray:
    """Number of positive solutions for centres (x, y, h) on a grid (floats; for the figure).

    Evaluates the cosine-form eliminant (:func:`eliminant.eliminant_coefficients`) and
    back-substitution numerically; roots by ``numpy.roots``.
    """
    cosf = eliminant.eliminant_coefficients("cosine")
    params = [systems.COS[p] for p in systems.Q] + [systems.DIST[p] for p in systems.Q]
    coef_f = sp.lambdify(params, list(cosf), "numpy")
    pts = np.array([[float(p), float(q), 0.0] for p, q in triangle])
    pairs = ((0, 1), (1, 2), (2, 0))
    dist = [float(np.linalg.norm(pts[i] - pts[j])) for i, j in pairs]
    out = np.zeros((len(ys), len(xs)), dtype=int)
    for iy, yv in enumerate(ys):
        for ix, xv in enumerate(xs):
            rays = pts - np.array([xv, yv, h])
            n = np.linalg.norm(rays, axis=1)
            c12, c23, c31 = (float(rays[i] @ rays[j] / (n[i] * n[j])) for i, j in pairs)
            c = np.array(coef_f(c12, c23, c31, *dist), dtype=float)
            found = []
            for t in np.roots(c / np.max(np.abs(c))):
                # generous: a double root comes back as a close complex pair; Newton decides
                if abs(t.imag) > 1e-3 * max(1.0, abs(t)) or t.real <= 0:
                    continue
                a = float(np.sqrt(t.real))
                # s2 from pair (1,2), s3 from pair (3,1); keep the combinations that nearly fit
                # pair (2,3) and polish them on all three equations
                q = np.array(dist) ** 2
                for b in np.roots([1.0, -2 * c12 * a, a * a - q[0]]):
                    for e in np.roots([1.0, -2 * c31 * a, a * a - q[2]]):
                        start = np.array([a, b.real, e.real])
                        if abs(_residual(start, (c12, c23, c31), q)[1]) > 1e-2 * q.max():
                            continue
                        sol = _polish(start, (c12, c23, c31), dist)
                        if (
                            sol is not None
                            and min(sol) > 0
                            and not any(np.allclose(sol, f, rtol=1e-5) for f in found)
                        ):
                            found.append(sol)
            out[iy, ix] = len(found)
    return out


def primitive_eliminant(values) -> sp.Poly:
    """The eliminant of an instance (Sylvester route), primitive."""
    system = systems.instance_system(values)
    return primitive_in(
        eliminant.ROUTES["sylvester"](system, systems.LAMBDAS).eliminant.as_expr(), L1
    )[1]
