"""resection — Závoti's non-iterative three-point space resection, numeric runtime.

Numpy at run time, plus the optional extension ``resection._p3p_c`` compiled at install time
from the generated C solver (:mod:`resection.compiled`); nothing here imports sympy or
``derivations``. Convention (eq. 1 of
the paper): object point = projection centre + λ · R · (x − x0, y − y0, −z), where z is the
camera constant and R maps image-space vectors to object space.
"""

from resection.options import P3POptions
from resection.pose import Pose
from resection.rotations import (  # Cayley (eqs. 2–3), quaternion, ω-φ-κ, axis-angle
    axis_angle_to_matrix,
    cayley_to_matrix,
    cayley_to_quaternion,
    matrix_to_axis_angle,
    matrix_to_cayley,
    matrix_to_opk,
    matrix_to_quaternion,
    opk_to_matrix,
    quaternion_to_cayley,
    quaternion_to_matrix,
)
from resection.solver import P3PBatch, p3p, p3p_batch, resolve_backend

__version__ = "0.1.0"

__all__ = ["__version__"]
__all__ += [
    "axis_angle_to_matrix",
    "cayley_to_matrix",
    "cayley_to_quaternion",
    "matrix_to_axis_angle",
    "matrix_to_cayley",
    "matrix_to_opk",
    "matrix_to_quaternion",
    "opk_to_matrix",
    "quaternion_to_cayley",
    "quaternion_to_matrix",
]
__all__ += ["P3PBatch", "P3POptions", "Pose", "p3p", "p3p_batch", "resolve_backend"]
from resection.classical import Resection, resect_classical  # noqa: E402
from resection.n_point import resect  # noqa: E402  (n-point resection)

__all__ += ["Resection", "resect", "resect_classical"]
from resection.camera import Camera  # noqa: E402  (pixel intrinsics, distortion)

__all__ += ["Camera"]
from resection._validation import PointAtCentreWarning  # noqa: E402
from resection.solver import MIN_SCALE_RATIO  # noqa: E402  (see P3PBatch.point_at_centre)

__all__ += ["MIN_SCALE_RATIO", "PointAtCentreWarning"]
