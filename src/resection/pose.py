"""A camera pose in the paper's convention, and conversions to OpenCV and PoseLib.

Eq. 1: X = X0 + λ R (x, y, −z)ᵀ. The image frame is photogrammetric: x right, y up, the camera
looking along −z, so a ray has image-frame direction (x, y, −z). R maps image-frame vectors to
object space, X0 is the projection centre.

OpenCV and PoseLib use a camera frame with +z forward (and, for OpenCV pixels, y down):
x_cam = R_c X + t. The same ray in that frame is F (x, y, −z) with the fixed axis flip
F = diag(1, −1, −1) (x kept, y and z reversed: y up ↔ y down, −z ↔ +z forward). Hence

    x_cam = F Rᵀ (X − X0)   ⇒   R_c = F Rᵀ,   t = −R_c X0,
    R = R_cᵀ F,   X0 = −R_cᵀ t.

Image coordinates relate the same way: for a pinhole with focal length f and principal point
(cx, cy) in pixels (u right, v down), x = u − cx, y = cy − v and z = f.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

import numpy as np
from numpy.typing import ArrayLike, NDArray

from resection import rotations
from resection._validation import real_array
from resection.condition import condition as _condition

Array = NDArray[np.float64]

#: Default | |q| − 1 | accepted from quaternions read from text (printed to ~8 digits).
TEXT_QUATERNION_TOLERANCE = 1e-6

#: The fixed axis flip between eq. 1's image frame and the OpenCV/PoseLib camera frame.
AXIS_FLIP = np.diag([1.0, -1.0, -1.0])


def from_camera_frame(camera_rotation: ArrayLike, translation: ArrayLike) -> tuple[Array, Array]:
    """(R, X0) of eq. 1 from x_cam = R_c X + t (OpenCV/PoseLib), vectorised over leading axes."""
    rc = np.asarray(camera_rotation, dtype=float)
    t = np.asarray(translation, dtype=float)
    rct = np.swapaxes(rc, -1, -2)
    return rct @ AXIS_FLIP, -np.einsum("...ij,...j->...i", rct, t)


def to_camera_frame(rotation: ArrayLike, centre: ArrayLike) -> tuple[Array, Array]:
    """(R_c, t) with x_cam = R_c X + t from eq. 1's (R, X0), vectorised over leading axes."""
    r = np.asarray(rotation, dtype=float)
    rc = AXIS_FLIP @ np.swapaxes(r, -1, -2)
    return rc, -np.einsum("...ij,...j->...i", rc, np.asarray(centre, dtype=float))


def _vector3(value: ArrayLike, name: str) -> Array:
    """Three finite reals (any shape holding three); ``ValueError`` naming ``name``."""
    v = real_array(value, name).reshape(-1)
    if v.shape != (3,) or not np.isfinite(v).all():
        raise ValueError(f"{name}: expected 3 finite values")
    return v


@dataclass(frozen=True, eq=False)  # arrays: no elementwise-ambiguous __eq__
class Pose:
    """Exterior orientation: ``rotation`` R (3×3, image → object, eq. 1), ``centre`` X0 (3,),
    ``scales`` (λ1, λ2, λ3) when it comes from a solver (else ``None``).

    ``condition`` (for a pose from :func:`resection.p3p`, else ``None``; computed on first
    access from ``problem``, the object points and camera constant it was solved from):
    1/σ_min of the Jacobian of the
    image tangents (x/z, y/z) with respect to (rotation increment in rad, centre increment in
    units of the mean range), at this pose (:func:`resection.condition.condition`). To first order
    a relative error η of the input moves the pose by ``condition · η`` — e.g. with float64
    data (η ≈ 1e-16 × (1 + coordinate offset / range)) the pose is recoverable to 1e-9 when
    ``condition · η ≤ 1e-9``. About 1–10 for a well-spread view; it grows without bound
    towards the danger cylinder (two solutions merging) and collinear object points, where
    the pose is not determined by the data (there it is capped at
    :data:`resection.condition.CONDITION_LIMIT` = 1/ε: always finite).
    """

    rotation: Array
    centre: Array
    scales: tuple[float, float, float] | None = None
    problem: tuple[Array, float] | None = field(default=None, repr=False)

    @cached_property
    def condition(self) -> float | None:
        """See the class docstring (computed once, on first access: it costs an SVD)."""
        if self.problem is None:
            return None
        return _condition(self.rotation, self.centre, *self.problem)

    @property
    def cayley(self) -> tuple[float, float, float] | None:
        """Cayley parameters (a, b, c) of eqs. 2–3, or ``None`` within 1e-6 rad of 180°."""
        try:
            abc = rotations.matrix_to_cayley(self.rotation)
        except ValueError:
            return None
        return (float(abc[0]), float(abc[1]), float(abc[2]))

    @property
    def quaternion(self) -> Array:
        """Unit quaternion (w, x, y, z) of R (w ≥ 0), see :mod:`resection.rotations`."""
        return rotations.matrix_to_quaternion(self.rotation)

    @property
    def opk(self) -> Array:
        """(ω, φ, κ) in radians with R = R_X(ω) R_Y(φ) R_Z(κ), see :mod:`resection.rotations`."""
        return rotations.matrix_to_opk(self.rotation)

    # ----------------------------------------------------------------------- camera frames

    def camera_rotation(self) -> Array:
        """R_c = F Rᵀ: object → camera (+z forward, y down) as used by OpenCV and PoseLib."""
        return to_camera_frame(self.rotation, self.centre)[0]

    def to_opencv(self) -> tuple[Array, Array]:
        """(rvec, tvec) with x_cam = Rodrigues(rvec) X + tvec (OpenCV's solvePnP output)."""
        rc, t = to_camera_frame(self.rotation, self.centre)
        axis, angle = rotations.matrix_to_axis_angle(rc)
        return axis * angle, t

    @classmethod
    def from_opencv(cls, rvec: ArrayLike, tvec: ArrayLike) -> Pose:
        """The pose of OpenCV's (rvec, tvec); ``ValueError`` naming the argument for values
        that are not three finite reals or an ``rvec`` whose length (the angle) overflows."""
        r, t = _vector3(rvec, "rvec"), _vector3(tvec, "tvec")
        try:
            rc = rotations.rotation_vector_to_matrix(r)
        except ValueError as exc:
            raise ValueError(f"rvec: {exc}".replace("rvec: vector: ", "rvec: ")) from None
        return cls(*from_camera_frame(rc, t))

    def to_poselib(self) -> tuple[Array, Array]:
        """(q, t) of PoseLib's ``CameraPose``: q = (w, x, y, z) of R_c, x_cam = R_c X + t."""
        rc, t = to_camera_frame(self.rotation, self.centre)
        return rotations.matrix_to_quaternion(rc), t

    @classmethod
    def from_poselib(
        cls, q: ArrayLike, t: ArrayLike | None = None, *, tol: float = TEXT_QUATERNION_TOLERANCE
    ) -> Pose:
        """The pose of PoseLib's ``CameraPose`` (pass the object, or q and t) — equally the
        COLMAP conversion: an ``images.txt`` line's QW QX QY QZ and TX TY TZ are q = (w, x, y, z)
        of R_c and t with x_cam = R_c X + t (world to camera, +z forward, y down).

        ``tol`` bounds | |q| − 1 |: a quaternion within it is normalised, one beyond it is a
        ``ValueError``. The default, :data:`TEXT_QUATERNION_TOLERANCE` (1e-6), admits printed
        values (COLMAP writes about 9e-8 off unit length) and still catches a wrong column.
        """
        if t is None and hasattr(q, "q") and hasattr(q, "t"):
            q, t = q.q, q.t
        if t is None:
            raise ValueError("t: required unless a CameraPose is given")
        tt = _vector3(t, "t")
        rc = rotations.quaternion_to_matrix(real_array(q, "q").reshape(-1), tol=tol)
        return cls(*from_camera_frame(rc, tt))
