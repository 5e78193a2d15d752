"""Random P3P problems with known ground truth, in eq. 1's convention.

Two protocols (:data:`PROTOCOLS`):

* ``poselib`` — PoseLib's generator: uniform random rotation, t uniform in [−1, 1]³,
  image points uniform in a 70° field of view, depths (distance along the ray) in [0.1, 10];
* ``aerial`` — a near-nadir frame camera (camera constant 120 mm, 230 mm format) over flat
  terrain, flying height 800–1500 m, tilts ω, φ within ±3°, heading κ uniform in (−180°, 180°],
  object coordinates UTM-like (X ≈ 5·10⁵ m, Y ≈ 5.2·10⁶ m).

:func:`half_turn_problem` is the test case of the 180° remedy.

Both build their problems in :mod:`resection.reproducible` arithmetic (no BLAS, no libm), so a
seed gives the same problems bit for bit on every CPU: the counts the lecture prints (ground
truth found, spurious poses) sit on tolerances that a last-bit change of a UTM-sized object
coordinate can move for an ill-conditioned problem.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from resection import reproducible, rotations
from resection.pose import AXIS_FLIP

Array = NDArray[np.float64]


@dataclass(frozen=True)
class Problems:
    """N problems in eq. 1's convention with ground truth."""

    image: Array  # (N, 3, 2) reduced image coordinates
    objects: Array  # (N, 3, 3)
    camera_constant: Array  # (N,)
    rotation: Array  # (N, 3, 3) ground truth R (image → object)
    centre: Array  # (N, 3) ground truth X0

    def __len__(self) -> int:
        return self.image.shape[0]

    def __getitem__(self, index: slice) -> Problems:
        """The problems ``index`` (a slice) of this set."""
        return Problems(
            *(v[index] for v in (self.image, self.objects, self.camera_constant,
                                 self.rotation, self.centre))
        )  # fmt: skip

    def bearings(self) -> Array:
        """Unit ray directions in the OpenCV/PoseLib camera frame, F (x, y, −z) / |·|."""
        v = np.concatenate(
            [self.image, -self.camera_constant[:, None, None] * np.ones((1, 3, 1))], -1
        )
        v = reproducible.matmul(v, AXIS_FLIP)
        return v / reproducible.norm(v)[..., None]

    def normalised_image(self) -> Array:
        """OpenCV normalised image coordinates (x/z, −y/z) (camera matrix = identity)."""
        return self.image * np.array([1.0, -1.0]) / self.camera_constant[:, None, None]


def _random_rotations(n: int, rng: np.random.Generator) -> Array:
    q = rng.normal(size=(n, 4))
    return rotations.quaternion_to_matrix(q / reproducible.norm(q)[:, None], tol=1e-12)


def poselib_protocol(n: int, rng: np.random.Generator, fov_deg: float = 70.0) -> Problems:
    """PoseLib's absolute-pose generator (benchmark/problem_generator.cc) for P3P.

    R_c uniform, t ∈ [−1, 1]³; x = (u, v, 1)/|·| with u, v uniform in ±tan(fov/2); the point
    is X = R_cᵀ(depth · x − t), depth ∈ [0.1, 10]. Converted to eq. 1 with z = 1.
    """
    rc = _random_rotations(n, rng)
    t = rng.uniform(-1.0, 1.0, (n, 3))
    sin, cos = reproducible.sincos(np.radians(fov_deg) / 2.0)
    s = sin / cos
    uv = rng.uniform(-s, s, (n, 3, 2))
    x = np.concatenate([uv, np.ones((n, 3, 1))], -1)
    x /= reproducible.norm(x)[..., None]
    depth = rng.uniform(0.1, 10.0, (n, 3, 1))
    objects = reproducible.matmul(x * depth - t[:, None], rc)  # rows (R_cᵀ (d x − t))ᵀ
    rotation = reproducible.matmul(np.swapaxes(rc, -1, -2), AXIS_FLIP)  # R = R_cᵀ F
    centre = -reproducible.matmul(t[:, None], rc)[:, 0]  # X0 = −R_cᵀ t
    image = uv * np.array([1.0, -1.0])  # (x, y) = (u, −v) for z = 1
    return Problems(image, objects, np.ones(n), rotation, centre)


def half_turn_problem(delta: float, seed: int) -> Problems:
    """One PoseLib-protocol problem (seeded) whose ground-truth rotation is turned to the angle
    π − δ about a random axis, the camera-frame geometry kept: X = X0 + R (R_oldᵀ (X_old − X0)).
    The test case of the 180° remedy (the Cayley vector tan(θ/2)·n is unbounded there)."""
    rng = np.random.default_rng(seed)
    base = poselib_protocol(1, rng)
    r = rotations.axis_angle_to_matrix(rng.normal(size=3), np.pi - delta)
    rel = (base.objects[0] - base.centre[0]) @ base.rotation[0]
    objects = base.centre[0] + rel @ r.T
    return Problems(base.image, objects[None], base.camera_constant, r[None], base.centre)


def aerial_protocol(n: int, rng: np.random.Generator) -> Problems:
    """Near-nadir aerial frame camera over flat terrain (see the module docstring)."""
    z = 0.120
    half = 0.115
    tilt = np.radians(3.0)
    opk = np.stack(
        [rng.uniform(-tilt, tilt, n), rng.uniform(-tilt, tilt, n), rng.uniform(-np.pi, np.pi, n)],
        axis=-1,
    )
    rotation = reproducible.opk_to_matrix(*np.moveaxis(opk, -1, 0))
    terrain = 250.0
    height = rng.uniform(800.0, 1500.0, n)
    centre = np.stack(
        [5.0e5 + rng.uniform(-2e3, 2e3, n), 5.2e6 + rng.uniform(-2e3, 2e3, n), terrain + height],
        axis=-1,
    )
    image = rng.uniform(-half, half, (n, 3, 2))
    v = np.concatenate([image, -z * np.ones((n, 3, 1))], -1)
    d = reproducible.matmul(v, np.swapaxes(rotation, -1, -2))  # object-space ray directions
    lam = (terrain - centre[:, None, 2]) / d[..., 2]
    objects = centre[:, None] + lam[..., None] * d
    return Problems(image, objects, np.full(n, z), rotation, centre)


PROTOCOLS = {"poselib": poselib_protocol, "aerial": aerial_protocol}
