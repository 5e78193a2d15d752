"""The pencil of conics: eq. 12 as two homogeneous conics, a cubic and a pair of lines.

Eq. 12 in Gram form (:func:`.systems.gram_system`) is f_ij = λᵀ G_ij λ − D_ij with symmetric
3 × 3 matrices G_ij (:func:`conic_matrices`). The right-hand sides cancel in

    λᵀ C1 λ = D31 f12 − D12 f31,   C1 = D31 G12 − D12 G31,
    λᵀ C2 λ = D23 f12 − D12 f23,   C2 = D23 G12 − D12 G23,

two homogeneous conics through every solution of eq. 12 (:func:`pencil_identities`), and so is
every member C(η) = C1 + η C2 of their pencil. Its determinant is a cubic in η whose leading
coefficient is det C2 (:func:`pencil_cubic`). A real cubic has a real root η0, and C(η0) is
singular: a conic of rank ≤ 2 is a pair of lines through its null vector. Each line, put into
another member of the pencil, gives a quadratic for the direction of λ along it, and f12 gives
the scale: two lines times two directions are the four solution pairs ±λ of eq. 12 (Lambda
Twist, Persson & Nordberg 2018; Ding et al. 2023).

Why nothing is lost and nothing extra is found (:func:`route_is_exact`): every member of the
pencil vanishes on the solutions (the identities), and a point on two different members lies
on all of them, C1 and C2 included; with f12 = 0 and D12 ≠ 0 the identities then give
f31 = f23 = 0. So the route's solutions are exactly those of eq. 12 when the lines of the
singular member C0 are intersected with another member (:func:`singular_member`), provided
D12 ≠ 0 and C1, C2 are independent (proportional conics leave a curve of solutions). Where
det C2 = 0 the cubic drops a degree (its root went to η = ∞) and C2 itself is the singular
member. :func:`solve_instance` runs the route at high precision with mpmath; the tests compare
its λ1² with the roots of the canonical eliminant.
"""

from __future__ import annotations

from functools import cache

import mpmath
import sympy as sp

from derivations.elimination import systems
from derivations.exact import is_zero

#: The pencil parameter: C(η) = C1 + η C2.
eta = sp.Symbol("eta")


def conic_matrices(system, lams) -> tuple[list[sp.Matrix], list[sp.Expr]]:
    """([G12, G23, G31], [D12, D23, D31]) with f_ij = λᵀ G_ij λ − D_ij for each polynomial of
    ``system`` (eq. 12: homogeneous quadratic in ``lams`` minus a constant)."""
    matrices, constants = [], []
    for f in system:
        p = sp.Poly(sp.expand(f), *lams)
        if any(sum(m) not in (0, 2) for m in p.monoms()):
            raise ValueError("system: not a quadratic form in λ minus a constant (eq. 12)")
        m = sp.zeros(3, 3)
        for a in range(3):
            for b in range(3):
                mono = lams[a] * lams[b]
                coeff = p.coeff_monomial(mono)
                m[a, b] = coeff if a == b else coeff / 2
        matrices.append(m)
        constants.append(-p.coeff_monomial(1))
    return matrices, constants


def pencil(system, lams) -> tuple[sp.Matrix, sp.Matrix]:
    """(C1, C2) of the module docstring."""
    (m12, m23, m31), (d12, d23, d31) = conic_matrices(system, lams)
    return d31 * m12 - d12 * m31, d23 * m12 - d12 * m23


def pencil_identities(system, lams) -> bool:
    """λᵀ C1 λ = D31 f12 − D12 f31 and λᵀ C2 λ = D23 f12 − D12 f23, expanded exactly."""
    f12, f23, f31 = system
    (_, _, _), (d12, d23, d31) = conic_matrices(system, lams)
    c1, c2 = pencil(system, lams)
    v = sp.Matrix(lams)
    one = (v.T * c1 * v)[0] - (d31 * f12 - d12 * f31)
    two = (v.T * c2 * v)[0] - (d23 * f12 - d12 * f23)
    return is_zero(sp.expand(one)) and is_zero(sp.expand(two))


def pencil_cubic(system, lams) -> sp.Poly:
    """det(C1 + η C2) as a polynomial in η: η³ det C2 + … + det C1."""
    c1, c2 = pencil(system, lams)
    return sp.Poly(sp.expand((c1 + eta * c2).det(method="berkowitz")), eta)


@cache
def gram_pencil_cubic() -> sp.Poly:
    """:func:`pencil_cubic` of the Gram form, coefficients in g_ij and D_ij."""
    return pencil_cubic(systems.gram_system(), systems.LAMBDAS)


def cubic_has_odd_degree() -> bool:
    """The Gram form's cubic has degree 3: its leading coefficient det C2 is not the zero
    polynomial, so for data with det C2 ≠ 0 the real cubic has a real root."""
    cubic = gram_pencil_cubic()
    return cubic.degree() == 3 and not is_zero(cubic.LC())


def route_is_exact(system, lams) -> bool:
    """The conditions of the module docstring under which the route finds exactly the solutions
    of eq. 12, checked for one instance: the identities hold, D12 ≠ 0, and C1, C2 are
    independent (some 2 × 2 minor of their entries is non-zero)."""
    c1, c2 = pencil(system, lams)
    (_, _, _), (d12, _, _) = conic_matrices(system, lams)
    independent = sp.Matrix([list(c1), list(c2)]).rank(simplify=True) == 2
    return pencil_identities(system, lams) and not is_zero(d12) and independent


def singular_member(system, lams, digits: int) -> tuple[mpmath.matrix, mpmath.matrix]:
    """(C0, partner): a singular member of the pencil and another member to intersect its lines
    with, at the working precision (call inside ``mpmath.workdps``): C0 = C1 + η0 C2 for the
    real root η0 of the cubic largest in magnitude, partner C2 (C0 − η0 C2 = C1, so the points
    found lie on both conics, for η0 = 0 too); or, where det C2 = 0 and the cubic has lost its
    degree, C0 = C2 and partner C1."""
    c1, c2 = pencil(system, lams)
    mc1, mc2 = _mp_matrix(c1), _mp_matrix(c2)
    cubic = pencil_cubic(system, lams)
    if cubic.degree() < 3:
        return mc2, mc1
    coefficients = [_mp(c) for c in cubic.all_coeffs()]
    roots = mpmath.polyroots(coefficients, maxsteps=200, extraprec=2 * digits)
    tiny = mpmath.mpf(10) ** (-digits)
    eta0 = max((r for r in roots if abs(mpmath.im(r)) <= tiny * max(1, abs(r))), key=abs)
    return mc1 + mpmath.re(eta0) * mc2, mc2


def _lines(c0: mpmath.matrix) -> list[mpmath.matrix]:
    """The two lines l± (λ·l = 0) of a singular symmetric conic C0 = ζ1 m1m1ᵀ + ζ2 m2m2ᵀ:
    λᵀC0λ = (√ζ1 m1·λ)² − (√−ζ2 m2·λ)², so l± = √ζ1 m1 ± √−ζ2 m2 (complex for a definite
    pair, whose real points reduce to the null vector)."""
    zeta, vectors = mpmath.eigsy(c0)
    k1, k2 = sorted(range(3), key=lambda k: -abs(zeta[k]))[:2]
    m1, m2 = vectors[:, k1], vectors[:, k2]
    a, b = mpmath.sqrt(zeta[k1]), mpmath.sqrt(-zeta[k2])
    return [a * m1 + b * m2, a * m1 - b * m2]


def _directions_on(line: mpmath.matrix, c1: mpmath.matrix) -> list[mpmath.matrix]:
    """The two directions λ on the plane λ·line = 0 with λᵀ C λ = 0 (C = ``c1``): λ = p + τ q
    for a basis p, q of the plane, τ from (qᵀCq) τ² + 2 (pᵀCq) τ + pᵀCp = 0."""
    k = max(range(3), key=lambda i: abs(line[i]))
    i, j = (m for m in range(3) if m != k)
    p, q = mpmath.matrix(3, 1), mpmath.matrix(3, 1)
    p[i], p[k] = 1, -line[i] / line[k]
    q[j], q[k] = 1, -line[j] / line[k]

    def form(u, w):
        return (u.T * c1 * w)[0]

    return [p + tau * q for tau in mpmath.polyroots([form(q, q), 2 * form(p, q), form(p, p)])]


def _mp(value: sp.Expr) -> mpmath.mpf:
    """An exact rational as an mpmath number at the working precision."""
    r = sp.Rational(value)
    return mpmath.mpf(int(r.p)) / int(r.q)


def _mp_matrix(m: sp.Matrix) -> mpmath.matrix:
    return mpmath.matrix([[_mp(v) for v in row] for row in m.tolist()])


def solve_instance(system, lams, digits: int = 60) -> list[tuple[mpmath.mpc, ...]]:
    """The four solutions λ of eq. 12 (one of each pair ±λ, complex ones included) of an exact
    instance by the pencil route, at ``digits`` significant digits: a singular member of the
    pencil (:func:`singular_member`), its line pair, a quadratic on each line, the scale from
    f12."""
    with mpmath.workdps(digits + 20):
        (m12, _, _), (d12, _, _) = conic_matrices(system, lams)
        c0, partner = singular_member(system, lams, digits)
        m = _mp_matrix(m12)
        out = []
        for line in _lines(c0):
            for w in _directions_on(line, partner):
                scale = mpmath.sqrt(_mp(d12) / (w.T * m * w)[0])
                out.append(tuple(scale * w[k] for k in range(3)))
        return out
