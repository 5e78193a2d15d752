"""Condition of a P3P pose: how far the data determine it (``Pose.condition``).

Eq. 1 forward, the collinearity equations, as the generated kernel
:func:`resection._generated.classical.collinearity` gives them, differentiated at the pose.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from resection._generated.classical import collinearity

Array = NDArray[np.float64]


def condition(rotation: Array, centre: Array, objects: Array, z: float) -> float:
    """1/σ_min(J) at the pose (R, X0): J (6×6) holds the derivatives of the image tangents
    (x/z, y/z) of the three points with respect to a rotation increment (rad) and the centre
    increment in units of the mean range d (eq. 1, generated collinearity kernel in the
    camera frame, where the ω-φ-κ increments at zero are the rotation increments).

    To first order a relative perturbation η of the data moves the pose by ``condition · η``
    (max |ΔR|, |ΔX0|/d). ``inf`` where J is singular: on the danger cylinder (where two
    solutions merge, a double root of eq. 12) and for collinear object points.
    """
    local = (objects - centre) @ rotation
    local = local / np.abs(local).max()  # J is scale-invariant; no overflow at 1e200
    j = _design_at_zero(local, z).reshape(-1, 6) / z
    d = float(np.mean(np.linalg.norm(local, axis=1)))
    j[:, :3] *= d
    if not np.all(np.isfinite(j)):
        return float("inf")
    smallest = float(np.linalg.svd(j, compute_uv=False)[-1])
    return 1.0 / smallest if smallest > 0 else float("inf")


def _design_at_zero(local: Array, z: float) -> Array:
    """∂(x, y)/∂(X0, Y0, Z0, ω, φ, κ) (n, 2, 6) of points ``local`` in the camera frame, at
    X0 = 0 and ω = φ = κ = 0 (cos = 1, sin = 0), from the generated kernel."""
    n = local.shape[0]
    out = collinearity(local[:, 0], local[:, 1], local[:, 2], z, 1.0, 1.0, 1.0, 0.0, 0.0, 0.0)
    return np.stack([np.broadcast_to(v, n) for v in out[3:]], axis=-1).reshape(n, 2, 6)
