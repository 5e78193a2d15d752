"""Condition of a P3P pose: how far the data determine it (``Pose.condition``).

Eq. 1 forward, the collinearity equations, as the generated kernel
:func:`resection._generated.classical.collinearity` gives them, differentiated at the pose.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from resection._generated.classical import collinearity

Array = NDArray[np.float64]

#: The largest condition reported: 1/ε of float64. A relative error of one rounding moves a
#: pose this ill-conditioned by 100 %, so the data do not determine it; an exactly singular
#: Jacobian (on the danger cylinder, collinear object points) reports this value, not ∞.
CONDITION_LIMIT = 1.0 / np.finfo(float).eps


def condition(rotation: Array, centre: Array, objects: Array, z: float) -> float:
    """1/σ_min(J) at the pose (R, X0): J (6×6) holds the derivatives of the image tangents
    (x/z, y/z) of the three points with respect to a rotation increment (rad) and the centre
    increment in units of the mean range d (eq. 1, generated collinearity kernel in the
    camera frame, where the ω-φ-κ increments at zero are the rotation increments).

    To first order a relative perturbation η of the data moves the pose by ``condition · η``
    (max |ΔR|, |ΔX0|/d). At most :data:`CONDITION_LIMIT` (1/ε), which it is where J is
    singular to working precision: on the danger cylinder (a double root of eq. 12) and for
    collinear object points.
    """
    local = (objects - centre) @ rotation
    local = local / np.abs(local).max()  # J is scale-invariant; no overflow at 1e200
    j = _design_at_zero(local, z).reshape(-1, 6) / z
    d = float(np.mean(np.linalg.norm(local, axis=1)))
    j[:, :3] *= d
    if not np.all(np.isfinite(j)):
        return CONDITION_LIMIT
    sigma = np.linalg.svd(j, compute_uv=False)
    # relative to σ_max: J's own rounding (ε σ_max) bounds how small σ_min can be resolved
    if not sigma[-1] > sigma[0] / CONDITION_LIMIT:
        return CONDITION_LIMIT
    return min(1.0 / float(sigma[-1]), CONDITION_LIMIT)


def _design_at_zero(local: Array, z: float) -> Array:
    """∂(x, y)/∂(X0, Y0, Z0, ω, φ, κ) (n, 2, 6) of points ``local`` in the camera frame, at
    X0 = 0 and ω = φ = κ = 0 (cos = 1, sin = 0), from the generated kernel."""
    n = local.shape[0]
    out = collinearity(local[:, 0], local[:, 1], local[:, 2], z, 1.0, 1.0, 1.0, 0.0, 0.0, 0.0)
    return np.stack([np.broadcast_to(v, n) for v in out[3:]], axis=-1).reshape(n, 2, 6)
