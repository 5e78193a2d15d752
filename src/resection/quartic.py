"""Real roots of cubics and quartics in closed form, vectorised (generic numerics, numpy).

Used by :mod:`resection.p3p` for the eliminant of eq. 12. Ferrari's method through the
resolvent cubic. The roots are not polished here: the caller's Newton steps on the λ system
(eq. 12) polish λ, and with it the root, at no extra cost. Roots of a complex pair
whose imaginary part is small relative to the root are returned as *candidates* (their real
part): near a double root rounding can turn two close real roots into a complex pair, and the
caller's polish on the λ system decides whether a real solution is there. Such a pair
α ± iβ is returned as the two starts α − β and α + β (a Newton step on the quartic would
pull both towards α and merge them).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from resection._generated.constants import NEAR_REAL

Array = NDArray[np.float64]

#: A complex pair y = α ± iβ counts as a real candidate α when β ≤ NEAR_REAL · (1 + |α|)
#: (NEAR_REAL shared with the C driver, generated).


def cubic_largest_root(b: Array, c: Array, d: Array) -> Array:
    """The largest real root of x³ + b x² + c x + d (Cardano / trigonometric).

    Not polished: the root only has to be good enough for Ferrari's quadratics, and the
    caller's Newton steps on eq. 12 polish the result. Measured in the C solver, one Newton
    step here cost 8–10 ns of about 305 ns per problem and changed neither the accuracy on
    20,000 PoseLib-protocol problems nor the aerial misses beyond noise (58 against 61 per 10⁶).
    """
    # (multiplications by the constant reciprocals, as in the generated C, where a division by
    # 3 or 27 is a true division)
    p = c - b * b * (1.0 / 3.0)
    q = (b * b * (2.0 / 27.0) - c * (1.0 / 3.0)) * b + d
    disc = 0.25 * q * q + p * p * p * (1.0 / 27.0)
    with np.errstate(invalid="ignore", divide="ignore"):
        # Cardano with one cube root: the larger-magnitude term, the other from their product
        big = -0.5 * q - np.copysign(np.sqrt(np.maximum(disc, 0.0)), q)
        w = np.cbrt(big)
        one = np.where(w != 0, w - p / (3.0 * np.where(w != 0, w, 1.0)), 0.0)
        rho = np.sqrt(np.maximum(p * (-1.0 / 3.0), 0.0))
        cosarg = np.clip(np.where(rho > 0, -0.5 * q / (rho * rho * rho), 0.0), -1.0, 1.0)
        three = 2.0 * rho * np.cos(np.arccos(cosarg) * (1.0 / 3.0))
    return np.where(disc > 0, one, three) - b * (1.0 / 3.0)


def quartic_roots(e4: Array, e3: Array, e2: Array, e1: Array, e0: Array) -> tuple[Array, Array]:
    """Real roots (and near-real candidates) of e4 u⁴ + e3 u³ + e2 u² + e1 u + e0.

    Returns ``(roots, ok)`` of shape ``(..., 4)``: ``ok`` marks the entries that are real
    roots or near-real candidates; the others are meaningless. Non-finite coefficients or a
    vanishing leading coefficient give no roots.
    """
    e4, e3, e2, e1, e0 = np.broadcast_arrays(
        *(np.asarray(v, dtype=float) for v in (e4, e3, e2, e1, e0))
    )
    with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
        # Ferrari loses the ordinary roots when one root is huge (e4 ≈ 0): then solve the
        # reversed polynomial, whose roots are 1/u, and invert
        flip = np.abs(e0) > np.abs(e4)
        c4, c3, c1, c0 = (np.where(flip, s, t) for s, t in ((e0, e4), (e1, e3), (e3, e1), (e4, e0)))
        inv = 1.0 / c4  # (one division and four products, as in the generated C)
        b, c, d, e = c3 * inv, e2 * inv, c1 * inv, c0 * inv
        # depressed quartic y⁴ + p y² + q y + r, u = y − b/4
        bb = b * b
        p = c - 0.375 * bb
        q = (0.125 * bb - 0.5 * c) * b + d
        r = ((-0.01171875 * bb + 0.0625 * c) * b - 0.25 * d) * b + e
        # resolvent: 8m³ + 8p m² + (2p² − 8r) m − q² = 0 has a root m ≥ 0
        m = cubic_largest_root(p, 0.25 * p * p - r, -0.125 * q * q)
        m = np.where(m > 0, m, 0.0)  # (NaN too, as in C)
        s2 = np.sqrt(2.0 * m)
        # q/(2√(2m)) written without the division: (q/(2√(2m)))² = (m + p/2)² − r
        t = np.copysign(np.sqrt(np.maximum((m + 0.5 * p) ** 2 - r, 0.0)), q)
        roots, ok = [], []
        for sign in (-1.0, 1.0):
            bq = sign * s2
            cq = 0.5 * p + m - sign * t
            disc = bq * bq - 4.0 * cq
            sd = np.sqrt(np.abs(disc))
            real = disc >= 0
            y1 = -0.5 * (bq + np.copysign(sd, bq))  # the larger-magnitude root, no cancellation
            y2 = np.where(
                y1 != 0, cq / np.where(y1 != 0, y1, 1.0), -0.5 * (bq - np.copysign(sd, bq))
            )
            # a near-real pair α ± iβ: rounding may have merged two close real roots, which lie
            # near α ± β; both are returned as starts for the caller's polish
            y1 = np.where(real, y1, -0.5 * bq - 0.5 * sd)
            y2 = np.where(real, y2, -0.5 * bq + 0.5 * sd)
            near = ~real & (0.5 * sd <= NEAR_REAL * (1.0 + np.abs(0.5 * bq)))
            roots += [y1, y2]
            ok += [real | near] * 2
        w = np.stack(roots, axis=-1) - 0.25 * b[..., None]
        u = np.where(flip[..., None], 1.0 / w, w)
        finite = np.isfinite(e4) & np.isfinite(e3) & np.isfinite(e2) & np.isfinite(e1)
        finite &= np.isfinite(e0)  # (as in C: an infinite coefficient can leave finite junk)
        good = np.stack(ok, axis=-1) & np.isfinite(u) & ((c4 != 0) & finite)[..., None]
        u = np.where(good, u, 0.0)
    return u, good
