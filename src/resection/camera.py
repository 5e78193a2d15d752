"""A camera model for real images: pixel intrinsics, Brown–Conrady distortion, eq. 1's frame.

Eq. 1 takes *photogrammetric image coordinates*: x right, y **up**, the camera looking along
−z, camera constant z, principal point (x0, y0). Pixel coordinates of OpenCV, COLMAP and most
image software put the origin at the top-left corner with u right and v (the row) **down**,
the camera looking along +z. :class:`Camera` states which of the two a set of measurements
uses (``y_axis``, no default) and converts them to eq. 1's coordinates:

============  =====================  =====================  ===========================
frame         x                      y                      viewing direction
============  =====================  =====================  ===========================
pixels        u right                v down (``"down"``)    +z (OpenCV, COLMAP)
eq. 1         x right                y up (``"up"``)        −z (photogrammetry, Bundler)
============  =====================  =====================  ===========================

Conversion (:meth:`Camera.image_coordinates`): the *distorted normalised* coordinates
(x̃, ỹ) = ((u − cx)/fx, (v − cy)/fy) of the measurement's own frame are undistorted to
(x̂, ŷ) (:meth:`Camera.undistort`), and eq. 1's reduced image coordinates are

    x = fx · x̂,   y = ∓ fx · ŷ   (− for ``y_axis="down"``, + for ``"up"``),   z = fx,

i.e. the ray (x̂, ±ŷ, 1) of the pinhole scaled to the camera constant fx, principal point at
the origin. A y-down measurement read as y-up is the mirror image of the scene, so the
distinction is never guessed.

Distortion (Brown–Conrady, OpenCV's formula and coefficient order k1, k2, p1, p2, k3), in the
normalised coordinates of the measurement's frame (as the lens was calibrated):

    r² = x² + y²,   radial = 1 + k1 r² + k2 r⁴ + k3 r⁶,
    x̃ = x · radial + 2 p1 x y + p2 (r² + 2 x²),
    ỹ = y · radial + p1 (r² + 2 y²) + 2 p2 x y.

Undistortion inverts it by Newton's method on the 2 × 2 Jacobian (quadratic convergence, all
points at once) and *checks* the result: every point must map back to its measurement within
``tolerance`` pixels and lie in the field where the model is one-to-one (no fold between it and
the centre, :meth:`Camera.in_field`); otherwise ``ValueError``.
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields

import numpy as np
from numpy.typing import ArrayLike, NDArray

from resection._validation import finite_array, real_array

Array = NDArray[np.float64]

Y_AXES = ("down", "up")
#: Default bound (pixels) on |distort(undistort(p)) − p| accepted by :meth:`Camera.undistort`.
UNDISTORT_TOLERANCE = 1e-9
UNDISTORT_ITERATIONS = 50
#: Points along the segment from the centre at which :meth:`Camera.in_field` tests a lens with
#: tangential terms.
FIELD_SAMPLES = 128


@dataclass(frozen=True)
class Camera:
    """Intrinsics of one camera: focal lengths ``fx``, ``fy`` and principal point ``cx``,
    ``cy`` (in the measurement unit, usually pixels), ``y_axis`` of the measurements ("down":
    OpenCV/COLMAP pixels, v grows downward; "up": photogrammetric image coordinates), and the
    Brown–Conrady coefficients ``k1``, ``k2``, ``k3`` (radial), ``p1``, ``p2`` (tangential) in
    OpenCV's convention (module docstring). Photogrammetric cameras: :meth:`photogrammetric`.
    """

    fx: float
    fy: float
    cx: float
    cy: float
    k1: float = 0.0
    k2: float = 0.0
    p1: float = 0.0
    p2: float = 0.0
    k3: float = 0.0
    y_axis: str = field(kw_only=True)

    def __post_init__(self) -> None:
        for f in fields(self):
            if f.name == "y_axis":
                continue
            value = float(finite_array(getattr(self, f.name), f.name, ()))
            object.__setattr__(self, f.name, value)
        if not (self.fx > 0 and self.fy > 0):
            raise ValueError("fx, fy: focal lengths must be positive")
        if not isinstance(self.y_axis, str) or self.y_axis not in Y_AXES:
            raise ValueError(
                f"y_axis: must be 'down' (pixels) or 'up' (eq. 1), not {self.y_axis!r:.40}"
            )

    @classmethod
    def photogrammetric(
        cls,
        camera_constant: float,
        principal_point: ArrayLike = (0.0, 0.0),
        *,
        k1: float = 0.0,
        k2: float = 0.0,
        k3: float = 0.0,
        p1: float = 0.0,
        p2: float = 0.0,
    ) -> Camera:
        """A camera measured in eq. 1's image coordinates (y up): fx = fy = z, (cx, cy) =
        (x0, y0)."""
        pp = finite_array(principal_point, "principal_point", (2,))
        z = camera_constant
        return cls(z, z, pp[0], pp[1], k1, k2, p1, p2, k3, y_axis="up")

    # ------------------------------------------------------------------- eq. 1's frame

    @property
    def camera_constant(self) -> float:
        """z of eq. 1 for :meth:`image_coordinates` (= fx, so x stays in measurement units)."""
        return self.fx

    @property
    def distorted(self) -> bool:
        return any((self.k1, self.k2, self.k3, self.p1, self.p2))

    def image_coordinates(
        self, points: ArrayLike, *, tolerance: float = UNDISTORT_TOLERANCE
    ) -> Array:
        """Eq. 1's reduced image coordinates (…, 2) (principal point at the origin, y up,
        camera constant :attr:`camera_constant`) of measurements ``points`` (…, 2)."""
        p = _points(points, "image_points")
        flat = p.reshape(-1, 2)
        with np.errstate(over="ignore", invalid="ignore"):
            norm = np.stack(
                [(flat[:, 0] - self.cx) / self.fx, (flat[:, 1] - self.cy) / self.fy], -1
            )
            _finite(norm, "image_points", "(u − cx)/fx, (v − cy)/fy")
            ideal = self.undistort(norm, tolerance=tolerance)
            sign = -1.0 if self.y_axis == "down" else 1.0
            out = np.stack([self.fx * ideal[:, 0], sign * self.fx * ideal[:, 1]], axis=-1)
        _finite(out, "image_points", "eq. 1's coordinates fx · (undistorted point)")
        return out.reshape(p.shape)

    def measurements(self, image: ArrayLike) -> Array:
        """Inverse of :meth:`image_coordinates`: the measurements (…, 2) in this camera's frame
        (distortion applied) of eq. 1's reduced image coordinates ``image`` (…, 2)."""
        xy = _points(image, "image")
        flat = xy.reshape(-1, 2)
        sign = -1.0 if self.y_axis == "down" else 1.0
        with np.errstate(over="ignore", invalid="ignore"):
            norm = np.stack([flat[:, 0] / self.fx, sign * flat[:, 1] / self.fx], axis=-1)
            _finite(norm, "image", "x/fx, y/fx")
            d = self.distort(norm)
            out = np.stack([self.cx + self.fx * d[:, 0], self.cy + self.fy * d[:, 1]], axis=-1)
        _finite(out, "image", "the measurements cx + fx · (distorted point)")
        return out.reshape(xy.shape)

    # -------------------------------------------------------------------- distortion

    def distort(self, normalised: ArrayLike) -> Array:
        """Brown–Conrady: distorted normalised coordinates (…, 2) of ideal ones (module
        docstring's formula)."""
        q = real_array(normalised, "normalised")
        x, y = q[..., 0], q[..., 1]
        r2 = x * x + y * y
        radial = 1.0 + r2 * (self.k1 + r2 * (self.k2 + r2 * self.k3))
        dx = x * radial + 2.0 * self.p1 * x * y + self.p2 * (r2 + 2.0 * x * x)
        dy = y * radial + self.p1 * (r2 + 2.0 * y * y) + 2.0 * self.p2 * x * y
        return np.stack([dx, dy], axis=-1)

    def _jacobian(self, x: Array, y: Array) -> tuple[Array, Array, Array, Array]:
        """∂(x̃, ỹ)/∂(x, y) of :meth:`distort`, element by element."""
        r2 = x * x + y * y
        radial = 1.0 + r2 * (self.k1 + r2 * (self.k2 + r2 * self.k3))
        dradial = self.k1 + r2 * (2.0 * self.k2 + 3.0 * self.k3 * r2)  # d radial / d r²
        a = radial + 2.0 * x * x * dradial + 2.0 * self.p1 * y + 6.0 * self.p2 * x
        b = 2.0 * x * y * dradial + 2.0 * self.p1 * x + 2.0 * self.p2 * y
        d = radial + 2.0 * y * y * dradial + 6.0 * self.p1 * y + 2.0 * self.p2 * x
        return a, b, b, d

    def in_field(self, x: ArrayLike, y: ArrayLike) -> NDArray[np.bool_]:
        """Whether ideal normalised points (x, y) lie in the *field* of the lens model: the
        region around the centre that :meth:`distort` maps one-to-one, where the segment from
        the centre to the point crosses no fold (Jacobian determinant and radial factor > 0 all
        along it). Beyond a fold the model maps other points onto the same measurements (a
        polynomial lens turns back, and with k3 > 0 out again), so no undistortion there can
        be trusted.

        Without tangential terms the field is the disc r² < u_f, u_f the smallest positive
        root of radial(u) = 1 + k1 u + k2 u² + k3 u³ and of d(r · radial)/dr =
        1 + 3 k1 u + 5 k2 u² + 7 k3 u³ (u = r²), found exactly from the two cubics. With
        tangential terms the determinant and the radial factor are tested at 128 points along
        the segment as well.
        """
        x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
        r2 = x * x + y * y
        inside = r2 < self._field_radius2()
        if self.p1 or self.p2:
            t = np.linspace(0.0, 1.0, FIELD_SAMPLES + 1)[1:]
            xs, ys = x[..., None] * t, y[..., None] * t
            a, b, c, d = self._jacobian(xs, ys)
            u = xs * xs + ys * ys
            radial = 1.0 + u * (self.k1 + u * (self.k2 + u * self.k3))
            inside &= np.all((a * d - b * c > 0) & (radial > 0), axis=-1)
        return inside

    def _field_radius2(self) -> float:
        """u_f of :meth:`in_field`: the smallest positive real root of the radial factor and of
        the radial stretch as cubics in u = r² (inf where neither has one)."""
        k1, k2, k3 = self.k1, self.k2, self.k3
        roots = [*np.roots([k3, k2, k1, 1.0]), *np.roots([7.0 * k3, 5.0 * k2, 3.0 * k1, 1.0])]
        positive = [r.real for r in roots if abs(r.imag) <= 1e-12 * abs(r) and r.real > 0]
        return min(positive, default=np.inf)

    def undistort(
        self,
        distorted: ArrayLike,
        *,
        tolerance: float = UNDISTORT_TOLERANCE,
        max_iterations: int = UNDISTORT_ITERATIONS,
    ) -> Array:
        """Ideal normalised coordinates (…, 2) whose :meth:`distort` is ``distorted``.

        Newton's method from x = x̃; converged when every point reproduces its measurement
        within ``tolerance`` pixels (normalised error × min(fx, fy)) with a positive Jacobian
        determinant. ``ValueError`` naming the first point that does not (outside the field
        where the lens model is one-to-one, or a non-convergent iteration).
        """
        target = real_array(distorted, "distorted")
        if not self.distorted:
            return target.astype(float, copy=True)
        t = target.reshape(-1, 2)
        x, y = t[:, 0].copy(), t[:, 1].copy()
        scale = min(self.fx, self.fy)
        with np.errstate(all="ignore"):
            active = np.arange(t.shape[0])
            for _ in range(max_iterations):  # (each point stops on its own: batch-independent)
                xa, ya = x[active], y[active]
                e = self.distort(np.stack([xa, ya], -1)) - t[active]
                going = np.abs(e).max(axis=1) * scale > 1e-3 * tolerance
                if not going.any():
                    break
                active, xa, ya, e = active[going], xa[going], ya[going], e[going]
                a, b, c, d = self._jacobian(xa, ya)
                det = a * d - b * c
                x[active] = xa - (d * e[:, 0] - b * e[:, 1]) / det
                y[active] = ya - (a * e[:, 1] - c * e[:, 0]) / det
            e = self.distort(np.stack([x, y], -1)) - t
            converged = np.abs(e).max(axis=1) * scale <= tolerance
            field = self.in_field(x, y)
        if not (converged & field).all():
            i = int(np.flatnonzero(~(converged & field))[0])
            if converged[i]:
                raise ValueError(
                    f"image_points: undistortion of point {i + 1} lands beyond a fold of the "
                    "distortion model, where other ideal points map onto the same measurement: "
                    "the measurement lies outside the lens model's field"
                )
            raise ValueError(
                f"image_points: undistortion of point {i + 1} did not converge within "
                f"{tolerance:g} px (outside the field where the distortion model is one-to-one?)"
            )
        return np.stack([x, y], -1).reshape(target.shape)


def _finite(values: Array, name: str, what: str) -> None:
    """``ValueError`` naming ``name`` where ``what`` overflowed float64 (extreme focal lengths
    or coordinates): never a non-finite number out of a finite input."""
    if not np.isfinite(values).all():
        raise ValueError(
            f"{name}: {what} overflow float64 for this camera (focal lengths "
            "and coordinates too far apart in scale): rescale the pixel unit"
        )


def _points(value: ArrayLike, name: str) -> Array:
    p = real_array(value, name)
    if p.ndim < 1 or p.shape[-1] != 2:
        raise ValueError(f"{name}: expected shape (..., 2), got {p.shape}")
    if not np.isfinite(p).all():
        raise ValueError(f"{name}: contains non-finite values")
    return p


def solver_input(
    camera: Camera | None,
    image_points: ArrayLike,
    camera_constant: float | None,
    principal_point: ArrayLike,
) -> tuple[ArrayLike, float, ArrayLike]:
    """(image points, z, principal point) for the solvers: with a ``camera``, eq. 1's reduced
    image coordinates of the measurements, its camera constant and (0, 0); without, the
    arguments as given (``camera_constant`` then required)."""
    if camera is None:
        if camera_constant is None:
            raise ValueError("camera_constant: required unless camera= is given")
        return image_points, camera_constant, principal_point
    if not isinstance(camera, Camera):
        raise ValueError(f"camera: expected a resection.Camera, got {type(camera).__name__}")
    if camera_constant is not None:
        raise ValueError("camera_constant: give either camera= or camera_constant, not both")
    if np.any(real_array(principal_point, "principal_point") != 0):
        raise ValueError("principal_point: given by camera= (its cx, cy); leave it out")
    return camera.image_coordinates(image_points), camera.camera_constant, (0.0, 0.0)
