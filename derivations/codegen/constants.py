"""The numerical constants both solver drivers share, defined once.

Emitted into ``src/resection/_generated/constants.py`` (the numpy driver) and as ``RP3P_``
``#define``s into the C export, so the two cannot drift apart.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Constant:
    """A named value of the drivers' numerics and what it decides."""

    name: str
    value: int | float
    doc: str

    @property
    def literal(self) -> str:
        """The value as a Python and C literal (the shortest repr that round-trips)."""
        return repr(self.value)


SOLVER = (
    Constant("NEWTON_STEPS", 1, "Newton steps on eq. 12 that every candidate takes."),
    Constant(
        "EXTRA_NEWTON_STEPS",
        20,
        "Further Newton steps, only for candidates whose relative residual of eq. 12 is still "
        "above CONVERGED_TOLERANCE (near a double root Newton converges linearly, and a small "
        "residual hides a large error: the residual is quadratic in the error there).",
    ),
    Constant("CONVERGED_TOLERANCE", 1e-13, "Relative residual of eq. 12 that ends Newton."),
    Constant(
        "STEP_TOLERANCE",
        1e-14,
        "Near a double root (twin roots, see TWIN) a candidate is converged only when, in "
        "addition, the Newton step is below this relative to lambda (1-norms).",
    ),
    Constant(
        "RESIDUAL_TOLERANCE",
        1e-8,
        "A candidate is a solution only if its relative residual of eq. 12 is below this.",
    ),
    Constant(
        "ACCEPT_STEP_TOLERANCE",
        1e-9,
        "Away from a double root, a candidate whose last mandatory Newton step is below this "
        "relative to lambda (1-norms) is converged without a residual test: Newton converges "
        "quadratically there, so the error after the step is of the order of its square.",
    ),
    Constant(
        "ORTHOGONALITY_TOLERANCE",
        1e-12,
        "An aligned R whose orthogonality defect sum_{i<=j} |(R R^T - I)_ij| exceeds this is "
        "replaced by the triad of eq. 6, kept only if its backward error is below "
        "BACKWARD_LIMIT.",
    ),
    Constant(
        "BACKWARD_LIMIT",
        1e-10,
        "A candidate whose backward error stays above this (rad) is rejected: every returned "
        "pose reprojects onto the input (the rest is the input's own rounding at large "
        "offsets).",
    ),
    Constant(
        "DUPLICATE_TOLERANCE",
        1e-9,
        "Two solutions whose lambda differ by less than this (relative) are one.",
    ),
    Constant(
        "RESOLUTION",
        1e3,
        "Two solutions closer than this many units of rounding of eq. 12, amplified by "
        "|J^-1|, cannot be told apart in float64: they are one (the same-root test).",
    ),
    Constant(
        "MIN_SCALE_RATIO",
        1e-7,
        "lambda_min / lambda_max below which a point counts as at the projection centre "
        "(not imaged).",
    ),
    Constant(
        "TWIN", 1e-4, "Roots of the eliminant closer than this (relative) are a near-double root."
    ),
    Constant(
        "NEAR_REAL",
        1e-2,
        "A complex pair a +- ib of the quartic counts as a real candidate a when "
        "b <= NEAR_REAL (1 + |a|).",
    ),
)
