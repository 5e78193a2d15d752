"""Arithmetic operation counts of the generated kernels (the study of notebook 07)."""

from __future__ import annotations

from derivations.codegen import classical
from derivations.codegen.catalogue import kernels


def operation_counts(n: int, iterations: float, triples: int = 4) -> dict[str, float]:
    """Arithmetic operations (sympy.count_ops after CSE) of the generated kernels.

    ``P3P, one triple``: scale_system + eliminant + object_dual_basis once, then per real
    root (up to four, all four counted) back_substitution + one side_residual + one
    side_newton_step + alignment + orthonormalisation + mean_centre (the C solver's kernels) —
    the quartic root finder and the other validity checks are hand-written and not counted,
    and the solver takes further Newton steps where a root's residual demands it, so this is
    a lower bound.

    ``direct (n points)``: ``triples`` P3P solves plus the reprojection of up to
    4·``triples`` candidates at n points (≈ 20 ops per point, estimated).

    ``classical (per iteration)``: the collinearity kernel at n points plus the normal
    equations (AᵀA and Aᵀl of a 2n × 6 system: 108 n) and a 6 × 6 Cholesky solve (≈ 144) —
    the last two estimated by formula, not counted. ``classical`` multiplies by
    ``iterations``.
    """
    k = {kern.name: kern.op_count for kern in kernels()}
    per_root = sum(
        k[name]
        for name in (
            "back_substitution",
            "side_residual",
            "side_newton_step",
            "alignment",
            "orthonormalisation",
            "mean_centre",
        )
    )
    one = k["scale_system"] + k["eliminant"] + k["object_dual_basis"] + 4 * per_root
    direct = triples * one + 4 * triples * n * 20
    per_iteration = n * (classical.kernel().op_count + 108) + 144
    return {
        "P3P, one triple": float(one),
        f"direct ({n} points)": float(direct),
        "classical, per iteration": float(per_iteration),
        f"classical ({iterations:g} iterations)": float(per_iteration * iterations),
    }
