"""Elimination of λ2, λ3 from eq. 12: Gröbner, Dixon, Sylvester, Grunert.

Modules (one job each): :mod:`.systems` (eq. 12 in coordinate, Gram and cosine form and the
proved links), :mod:`.groebner`, :mod:`.resultants` (Sylvester, Dixon/KSY), :mod:`.grunert`,
:mod:`.eliminant` (canonical eliminant, the four-route identity, API below),
:mod:`.solutions` (positive-solution counts, danger cylinder).

API for the code generator (cached; first call about 1–2 s)::

    from derivations.elimination import eliminant_coefficients, back_substitution
    eliminant_coefficients("gram")   # (e4, e3, e2, e1, e0): e4 λ1⁸ + e3 λ1⁶ + … + e0 = 0
    back_substitution("gram")        # {λ3: f(λ1), λ2: f(λ1, λ3)}  (evaluate λ3 first)

``"gram"`` is in g_ij = v_i·v_j (v_i = (x_i, y_i, −z)) and D_ij = X_ij² + Y_ij² + Z_ij²
(symbols :data:`.systems.GRAM`, :data:`.systems.D`; :func:`.systems.gram_values` gives them in
the paper's coordinates, read off the derived eq. 12). ``"cosine"`` is in cos γ_ij and d_ij
(only d_ij² occurs), s1, s2, s3 (symbols of :mod:`derivations.scale_factors`). The
coefficients are polynomials (not monic); the back-substitution is rational, valid where its
denominators do not vanish (generic configurations).
"""

from derivations.elimination.eliminant import (
    METHODS,
    back_substitution,
    eliminant_coefficients,
    instance_eliminant,
)

__all__ = [
    "METHODS",
    "back_substitution",
    "eliminant_coefficients",
    "instance_eliminant",
]
