"""An independent reference for P3P: every real solution of eq. 12 with all λ > 0, in mpmath.

Not the solver's numerics: the coefficients of Grunert's quartic G(v), v = λ3/λ1, are the
symbolic ones of :mod:`derivations.elimination.grunert` evaluated at 60 digits from the exact
binary values of the input; its roots by ``mpmath.polyroots``; λ1 from the link
λ1² k31(v) = D31; λ2 from *both* roots of eq. 12 for the pair (1, 2), kept where eq. 12 for
(2, 3) holds to 60-digit rounding — no linear back-substitution, which is what loses
solutions in floating point. Used by tests/test_point_order.py.
"""

from __future__ import annotations

from functools import cache

import mpmath as mp
import numpy as np
import sympy as sp

from derivations.elimination import grunert, systems

DIGITS = 60
_KEYS = ((1, 1), (2, 2), (3, 3), (1, 2), (2, 3), (3, 1))
_PAIRS = ((1, 2), (2, 3), (3, 1))


@cache
def _quartic():
    route = grunert.grunert(systems.gram_system(), systems.LAMBDAS)
    names = [systems.GRAM[k] for k in _KEYS] + [systems.D[p] for p in _PAIRS]
    return [sp.lambdify(names, c, "mpmath") for c in route.quartic.all_coeffs()]


def _dot(a, b):
    return sum(p * q for p, q in zip(a, b, strict=True))


def solutions(image: np.ndarray, objects: np.ndarray, z: float) -> list[np.ndarray]:
    """All solutions (λ1, λ2, λ3), every λ > 0, of the problem (principal point subtracted),
    as float64 arrays rounded from 60 digits, sorted by λ1."""
    with mp.workdps(DIGITS):
        v = [[mp.mpf(float(t)) for t in image[i]] + [-mp.mpf(float(z))] for i in range(3)]
        x = [[mp.mpf(float(t)) for t in objects[i]] for i in range(3)]
        g = {(i, j): _dot(v[i - 1], v[j - 1]) for i in (1, 2, 3) for j in (1, 2, 3)}
        d = {}
        for i, j in _PAIRS:
            diff = [a - b for a, b in zip(x[i - 1], x[j - 1], strict=True)]
            d[i, j] = _dot(diff, diff)
        coeffs = [f(*[g[k] for k in _KEYS], *[d[p] for p in _PAIRS]) for f in _quartic()]
        while coeffs and coeffs[0] == 0:
            coeffs = coeffs[1:]
        tiny = mp.mpf(10) ** (-(DIGITS * 2) // 3)
        found = []
        for root in mp.polyroots(coeffs, maxsteps=800, extraprec=4 * DIGITS):
            if abs(mp.im(root)) > tiny * (1 + abs(root)) or mp.re(root) <= 0:
                continue
            ratio = mp.re(root)
            k31 = g[1, 1] - 2 * ratio * g[3, 1] + ratio * ratio * g[3, 3]
            if k31 <= 0:
                continue
            l1 = mp.sqrt(d[3, 1] / k31)
            l3 = ratio * l1
            # eq. 12 for (1, 2) as a quadratic in λ2: both roots, checked on (2, 3)
            b, c = -2 * l1 * g[1, 2], l1 * l1 * g[1, 1] - d[1, 2]
            disc = b * b - 4 * g[2, 2] * c
            if disc < -tiny * b * b:
                continue
            sq = mp.sqrt(max(disc, 0))
            for l2 in ((-b - sq) / (2 * g[2, 2]), (-b + sq) / (2 * g[2, 2])):
                f23 = g[2, 2] * l2 * l2 - 2 * g[2, 3] * l2 * l3 + g[3, 3] * l3 * l3 - d[2, 3]
                if l2 > 0 and abs(f23) <= tiny * (d[2, 3] + g[2, 2] * l2 * l2):
                    found.append((l1, l2, l3))
        distinct = []
        for lam in found:
            if all(
                max(abs(p - q) for p, q in zip(lam, o, strict=True)) > tiny * max(lam)
                for o in distinct
            ):
                distinct.append(lam)
        return sorted((np.array([float(t) for t in lam]) for lam in distinct), key=lambda a: a[0])


def root_from(image: np.ndarray, objects: np.ndarray, z: float, lam: np.ndarray) -> list:
    """The root of eq. 12 that 60-digit Newton reaches from ``lam`` (mpmath values), or None
    if it does not converge: which exact solution a returned pose approximates."""
    with mp.workdps(DIGITS):
        v = [[mp.mpf(float(t)) for t in image[i]] + [-mp.mpf(float(z))] for i in range(3)]
        x = [[mp.mpf(float(t)) for t in objects[i]] for i in range(3)]
        d = {}
        for i, j in _PAIRS:
            diff = [a - b for a, b in zip(x[i - 1], x[j - 1], strict=True)]
            d[i, j] = _dot(diff, diff)
        current = mp.matrix([mp.mpf(float(t)) for t in lam])
        for _ in range(200):
            f, jac = mp.matrix(3, 1), mp.matrix(3, 3)
            for r, (i, j) in enumerate(_PAIRS):
                u = [
                    current[i - 1] * a - current[j - 1] * b
                    for a, b in zip(v[i - 1], v[j - 1], strict=True)
                ]
                f[r] = _dot(u, u) - d[i, j]
                jac[r, i - 1] = 2 * _dot(u, v[i - 1])
                jac[r, j - 1] = -2 * _dot(u, v[j - 1])
            try:
                step = mp.lu_solve(jac, f)
            except ZeroDivisionError:
                return None
            current -= step
            if mp.norm(step) <= mp.mpf(10) ** (-(DIGITS - 10)) * mp.norm(current):
                return [current[k] for k in range(3)]
        return None
