"""Input validation of every public function of ``resection`` (ValueError naming the argument
and the problem), the empty result when no physically valid solution exists, and degenerate or
near-degenerate geometry: the danger cylinder (both merging solutions, against an independent
50-digit reference), exact and near-180° rotations, and special configurations in which the
P3P route had gaps (found by these tests and fixed; the cases are kept as regression tests)."""

from __future__ import annotations

import io
import warnings
from pathlib import Path

import mpmath as mp
import numpy as np
import pytest
from helpers import (
    BACKWARD_CASES,
    BASE_DEPTH,
    HALF_TURNS,
    reprojection_angles,
    require,
    rotated_problem,
)

import resection
from resection import c_export, cli, rotations, solver
from resection.condition import CONDITION_LIMIT, condition
from resection.pose import Pose

#: every test here runs on both P3P backends (tests/conftest.py)
pytestmark = pytest.mark.usefixtures("both_backends")

# a well-posed P3P problem (points in front of a camera at the origin looking along −Z)
IMAGE = np.array([[0.1, 0.2], [-0.3, 0.1], [0.2, -0.25]])
OBJECTS = np.array([[1.0, 2.0, -5.0], [0.0, 1.0, -6.0], [2.0, 0.5, -5.5]])
# a well-posed n-point problem: six points seen from a known pose
_R6 = rotations.opk_to_matrix([0.1, -0.2, 0.3])
_C6 = np.array([1.0, -2.0, 10.0])
IMAGE6 = np.array([[0.1, 0.2], [-0.3, 0.1], [0.2, -0.25], [0.05, 0.3], [-0.2, -0.2], [0.3, 0.0]])
OBJECTS6 = _C6 + np.array([5.0, 6.0, 5.5, 7.0, 6.5, 5.2])[:, None] * (
    np.column_stack([IMAGE6, -np.ones(6)]) @ _R6.T
)


def _call(fn, args: dict, **changes):
    return fn(**{**args, **changes})


# ------------------------------------------------------------------------------ p3p


P3P = {"image_points": IMAGE, "object_points": OBJECTS, "camera_constant": 1.0}

BAD_COMMON = [
    # (argument, value, message regex) for p3p; p3p_batch gets the batched equivalents
    ("image_points", np.zeros((2, 2)), r"^image_points: expected shape \(3, 2\)"),
    ("image_points", np.zeros((3, 3)), r"^image_points: expected shape"),
    ("image_points", np.zeros(6), r"^image_points: expected shape"),
    ("image_points", [[0.1, 0.2], [0.3]], r"^image_points: not a real array"),
    ("image_points", "abc", r"^image_points: not a real array \(got a string"),
    ("image_points", None, r"^image_points: not a real array \(got None\)"),
    (
        "image_points",
        [[np.nan, 0.0], [0.1, 0.2], [0.3, 0.1]],
        r"^image_points: contains non-finite",
    ),
    (
        "image_points",
        [[np.inf, 0.0], [0.1, 0.2], [0.3, 0.1]],
        r"^image_points: contains non-finite",
    ),
    ("object_points", np.zeros((3, 2)), r"^object_points: expected shape \(3, 3\)"),
    ("object_points", np.zeros((4, 3)), r"^object_points: expected shape"),
    ("object_points", [["a", "b", "c"]] * 3, r"^object_points: not a real array \(got strings\)"),
    ("object_points", np.full((3, 3), -np.inf), r"^object_points: contains non-finite"),
    ("camera_constant", 0.0, r"^camera_constant: must be positive"),
    ("camera_constant", -2.0, r"^camera_constant: must be positive"),
    ("camera_constant", np.nan, r"^camera_constant: contains non-finite"),
    ("camera_constant", np.inf, r"^camera_constant: contains non-finite"),
    ("camera_constant", "one", r"^camera_constant: not a real array \(got a string"),
    ("camera_constant", "1.0", r"^camera_constant: not a real array \(got a string"),
    ("camera_constant", True, r"^camera_constant: not a real array \(got a boolean"),
    ("camera_constant", None, r"^camera_constant: required unless camera= is given"),
    (
        "camera_constant",
        10**400,
        r"^camera_constant: not a real array \(a value beyond the float64 range\)",
    ),
    ("principal_point", (0.0,), r"^principal_point: expected shape \(2\)"),
    ("principal_point", np.zeros((2, 2)), r"^principal_point: expected shape"),
    ("principal_point", (np.nan, 0.0), r"^principal_point: contains non-finite"),
]


@pytest.mark.parametrize(("name", "value", "message"), BAD_COMMON)
def test_p3p_rejects(name: str, value, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        _call(resection.p3p, P3P, **{name: value})


@pytest.mark.parametrize(
    ("name", "value", "message"),
    [
        (
            "object_points",
            [[1, 2, -5], [1, 2, -5], [2, 0.5, -5.5]],
            r"^object_points: points 1 and 2 coincide",
        ),
        (
            "object_points",
            [[1, 2, -5], [0, 1, -6], [1, 2, -5]],
            r"^object_points: points 3 and 1 coincide",
        ),
        ("object_points", [[0, 0, -5], [1, 1, -6], [3, 3, -8]], r"^object_points: .*collinear"),
        (
            "object_points",
            [[0, 0, -5], [1, 1, -6], [3, 3, -8 + 1e-14]],
            r"^object_points: .*collinear",
        ),
        (
            "image_points",
            [[0.1, 0.2], [0.2, -0.25], [0.2, -0.25]],
            r"^image_points: points 2 and 3 coincide",
        ),
    ],
)
def test_p3p_rejects_degenerate_geometry(name: str, value, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        _call(resection.p3p, P3P, **{name: value})


@pytest.mark.parametrize(
    ("image", "z"),
    [
        ([[0.0, 0.0], [1e-300, 0.0], [0.2, -0.25]], 1.0),  # rays 1 and 2: angle 1e-300 rad
        ([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]], 1e300),  # all three rays within 1e-300 rad
    ],
)
def test_p3p_rejects_parallel_rays(image, z: float) -> None:
    with pytest.raises(ValueError, match=r"^image_points: .*parallel"):
        resection.p3p(image, OBJECTS, z)


def test_p3p_rejects_complex_input() -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # a warning is not the documented ValueError
        with pytest.raises(ValueError, match=r"^image_points: "):
            resection.p3p(IMAGE + 1e-3j, OBJECTS, 1.0)


# ------------------------------------------------------------------------ p3p_batch

BATCH = {"image_points": IMAGE[None], "object_points": OBJECTS[None], "camera_constant": 1.0}


@pytest.mark.parametrize(
    ("name", "value", "message"),
    [
        ("image_points", IMAGE, r"^image_points: expected shape \(N, 3, 2\)"),
        ("image_points", np.zeros((2, 4, 2)), r"^image_points: expected shape"),
        ("image_points", "abc", r"^image_points: not a real array"),
        ("image_points", np.full((1, 3, 2), np.nan), r"^image_points: contains non-finite"),
        ("object_points", np.zeros((2, 3, 3)), r"^object_points: expected shape \(1, 3, 3\)"),
        ("object_points", OBJECTS, r"^object_points: expected shape"),
        ("object_points", np.full((1, 3, 3), np.inf), r"^object_points: contains non-finite"),
        ("camera_constant", 0.0, r"^camera_constant: must be positive"),
        ("camera_constant", [-1.0], r"^camera_constant: must be positive"),
        ("camera_constant", [1.0, 2.0], r"^camera_constant: expected shape"),
        ("camera_constant", np.nan, r"^camera_constant: contains non-finite"),
        ("principal_point", np.zeros(3), r"^principal_point: expected shape"),
        ("principal_point", np.zeros((2, 2)), r"^principal_point: expected shape"),
        ("principal_point", [np.inf, 0.0], r"^principal_point: contains non-finite"),
    ],
)
def test_p3p_batch_rejects(name: str, value, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        _call(resection.p3p_batch, BATCH, **{name: value})


def test_p3p_batch_degenerate_problems_have_no_solution() -> None:
    # a batch does not raise for per-problem degeneracy: such a problem has valid all False.
    # (Coincident IMAGE points are not here: two object points on one ray is a real
    # configuration with valid poses, which the batch returns; p3p refuses it, documented.)
    objects = np.stack(
        [
            OBJECTS,
            [[1, 2, -5], [1, 2, -5], [2, 0.5, -5.5]],  # coincident object points
            [[0, 0, -5], [1, 1, -6], [3, 3, -8]],  # collinear object points
            np.zeros((3, 3)),  # all object points coincide
        ]
    )
    res = resection.p3p_batch(np.stack([IMAGE] * 4), objects, 1.0)
    assert res.count.tolist()[0] >= 1
    assert res.count.tolist()[1:] == [0, 0, 0]
    assert np.all(res.rotation[1:] == 0) and np.all(res.centre[1:] == 0)


# --------------------------------------------------------------------------- resect

RESECT = {"image_points": IMAGE6, "object_points": OBJECTS6, "camera_constant": 1.0}


def test_the_backend_fixture_reaches_every_entry_point(
    both_backends: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    """p3p, p3p_batch and resect (whose P3P step takes its own ``backend``) all run the
    fixture's backend: otherwise the "[numpy]" cases would test the compiled solver."""
    real, seen = solver.resolve_backend, []

    def spy(name: str = "auto", **options: object) -> str:
        seen.append(real(name, **options))
        return seen[-1]

    monkeypatch.setattr(solver, "resolve_backend", spy)
    resection.p3p(IMAGE, OBJECTS, 1.0)
    resection.p3p_batch(IMAGE[None], OBJECTS[None], 1.0)
    resection.resect(**RESECT)
    assert len(seen) >= 3 and set(seen) == {both_backends}, seen


def test_resect_recovers_the_fixture_pose() -> None:  # the fixture itself is valid
    res = resection.resect(**RESECT)
    assert np.allclose(res.centre, _C6, atol=1e-9) and np.allclose(res.rotation, _R6, atol=1e-9)


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        ({"image_points": IMAGE6[:, :1]}, r"^image_points: expected shape \(n, 2\)"),
        ({"image_points": IMAGE6[None]}, r"^image_points: expected shape"),
        ({"object_points": OBJECTS6[:, :2]}, r"^object_points: expected shape \(n, 3\)"),
        ({"object_points": OBJECTS6[:5]}, r"^object_points: 5 points for 6 image points"),
        ({"image_points": IMAGE6[:3], "object_points": OBJECTS6[:3]}, r"^image_points: at least 4"),
        ({"image_points": "x"}, r"^image_points: not a real array"),
        (
            {"image_points": np.where(np.eye(6, 2) > 0, np.nan, IMAGE6)},
            r"^image_points: contains non-finite",
        ),
        (
            {"object_points": np.where(np.eye(6, 3) > 0, np.inf, OBJECTS6)},
            r"^object_points: contains non-finite",
        ),
        ({"camera_constant": 0.0}, r"^camera_constant: must be positive"),
        ({"camera_constant": -1.0}, r"^camera_constant: must be positive"),
        ({"camera_constant": np.inf}, r"^camera_constant: contains non-finite"),
        ({"principal_point": (1.0, 2.0, 3.0)}, r"^principal_point: expected shape \(2\)"),
        ({"principal_point": (np.nan, 0.0)}, r"^principal_point: contains non-finite"),
        (
            {"object_points": np.outer(np.arange(6.0), [1.0, 2.0, 3.0])},
            r"^object_points: .*collinear",
        ),
        ({"object_points": np.ones((6, 3))}, r"^object_points: .*(collinear|coincide)"),
        ({"ransac": True, "threshold": 0.0}, r"^threshold: must be finite and positive"),
        ({"ransac": True, "threshold": np.nan}, r"^threshold: must be finite and positive"),
        (
            {"ransac": True, "ransac_iterations": 0},
            r"^ransac_iterations: must be a positive integer",
        ),
        ({"max_iterations": 0}, r"^max_iterations: must be a positive integer"),
        ({"max_iterations": 2.5}, r"^max_iterations: must be a positive integer"),
    ],
)
def test_resect_rejects(changes: dict, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        _call(resection.resect, RESECT, **changes)


def test_resect_rejects_coincident_image_points() -> None:
    with pytest.raises(ValueError, match=r"^image_points: .*coincide"):
        resection.resect(np.zeros((6, 2)), OBJECTS6, 1.0)


def test_resect_rejects_a_bad_seed() -> None:
    with pytest.raises(ValueError, match=r"^seed: "):
        resection.resect(**RESECT, ransac=True, seed="x")


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        ({"initial_centre": [0.0, 0.0]}, r"^initial_centre: expected shape"),
        ({"initial_centre": [0.0, np.nan, 0.0]}, r"^initial_centre: contains non-finite"),
        ({"initial_opk": [[0.0, 0.0, 0.0]]}, r"^initial_opk: expected shape"),
        ({"initial_opk": [0.0, np.inf, 0.0]}, r"^initial_opk: contains non-finite"),
        ({"camera_constant": 0.0}, r"^camera_constant: must be positive"),
        ({"image_points": IMAGE6[:2], "object_points": OBJECTS6[:2]}, r"^image_points: at least 3"),
        ({"max_iterations": 0}, r"^max_iterations: must be a positive integer"),
    ],
)
def test_resect_classical_rejects(changes: dict, message: str) -> None:
    args = {**RESECT, "initial_centre": _C6 + 0.1, "initial_opk": [0.1, -0.2, 0.3]}
    with pytest.raises(ValueError, match=message):
        _call(resection.resect_classical, args, **changes)


# ------------------------------------------------------------------------ rotations

HALF_TURN = np.diag([1.0, -1.0, -1.0])
R = rotations.opk_to_matrix([0.1, 0.2, 0.3])
MATRIX_FUNCTIONS = [
    rotations.matrix_to_quaternion,
    rotations.matrix_to_cayley,
    rotations.matrix_to_opk,
    rotations.matrix_to_axis_angle,
]


@pytest.mark.parametrize("fn", MATRIX_FUNCTIONS, ids=lambda f: f.__name__)
@pytest.mark.parametrize(
    ("value", "kwargs", "message"),
    [
        (np.eye(2), {}, r"^rotation must have shape \(\.\.\., 3, 3\)"),
        (np.eye(3)[0], {}, r"^rotation must have shape"),
        ([["a"] * 3] * 3, {}, r"^rotation must hold real numbers"),
        (np.where(np.eye(3) > 0, np.nan, 0.0), {}, r"^rotation contains NaN or infinite"),
        (2 * np.eye(3), {}, r"^rotation is not orthonormal"),
        (R + 1e-6, {}, r"^rotation is not orthonormal"),
        (np.diag([1.0, 1.0, -1.0]), {}, r"^rotation is a reflection"),
        (R, {"tol": -1.0}, r"^tol must be a finite number"),
        (R, {"tol": np.nan}, r"^tol must be a finite number"),
    ],
)
def test_matrix_conversions_reject(fn, value, kwargs: dict, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        fn(value, **kwargs)


@pytest.mark.parametrize(
    ("fn", "args", "kwargs", "message"),
    [
        (rotations.matrix_to_cayley, (HALF_TURN,), {}, r"^rotation holds a rotation by 180°"),
        (rotations.matrix_to_cayley, (R,), {"margin": -1.0}, r"^margin must be a finite number"),
        (
            rotations.quaternion_to_cayley,
            ([0.0, 1.0, 0.0, 0.0],),
            {},
            r"^quaternion holds a rotation by 180°",
        ),
        (
            rotations.quaternion_to_cayley,
            ([1.0, 1.0, 0.0, 0.0],),
            {},
            r"^quaternion must be a unit quaternion",
        ),
        (
            rotations.quaternion_to_matrix,
            ([2.0, 0.0, 0.0, 0.0],),
            {},
            r"^quaternion must be a unit quaternion",
        ),
        (
            rotations.quaternion_to_matrix,
            ([1.0, 0.0, 0.0],),
            {},
            r"^quaternion must have shape \(\.\.\., 4\)",
        ),
        (rotations.quaternion_to_matrix, ([np.nan, 0, 0, 0],), {}, r"^quaternion contains NaN"),
        (rotations.cayley_to_matrix, ([1.0, 2.0],), {}, r"^cayley must have shape \(\.\.\., 3\)"),
        (
            rotations.cayley_to_matrix,
            ([1.0, np.inf, 0.0],),
            {},
            r"^cayley contains NaN or infinite",
        ),
        (
            rotations.cayley_to_matrix,
            ([1.0, 2.0, 3.0 + 1j],),
            {},
            r"^cayley must hold real numbers",
        ),
        (rotations.cayley_to_matrix, ([[1.0, 2.0, 3.0], [1.0]],), {}, r"^cayley cannot be read"),
        (rotations.cayley_to_quaternion, ("abc",), {}, r"^cayley must hold real numbers"),
        (rotations.axis_angle_to_matrix, ([0.0, 0.0, 0.0], 1.0), {}, r"^axis must be non-zero"),
        (rotations.axis_angle_to_matrix, ([1.0, 0.0], 1.0), {}, r"^axis must have shape"),
        (rotations.axis_angle_to_matrix, ([1.0, 0.0, 0.0], np.nan), {}, r"^angle contains NaN"),
        (
            rotations.axis_angle_to_matrix,
            ([1.0, 0.0, 0.0], "x"),
            {},
            r"^angle must hold real numbers",
        ),
        (rotations.opk_to_matrix, ([0.1, 0.2],), {}, r"^angles must have shape \(\.\.\., 3\)"),
        (rotations.opk_to_matrix, ([0.1, np.inf, 0.2],), {}, r"^angles contains NaN"),
        (rotations.skew, ([1.0, 2.0],), {}, r"^vector must have shape"),
    ],
)
def test_rotation_functions_reject(fn, args: tuple, kwargs: dict, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        fn(*args, **kwargs)


@pytest.mark.parametrize(
    ("fn", "args", "message"),
    [
        (Pose.from_opencv, ([0.0, 0.0], [0.0, 0.0, 1.0]), r"^rvec: expected 3 finite values"),
        (Pose.from_opencv, ([0.0, 0.0, np.nan], [0.0, 0.0, 1.0]), r"^rvec: "),
        (Pose.from_opencv, ([0.0, 0.0, 0.0], [0.0, 1.0]), r"^tvec: expected 3 finite values"),
        (Pose.from_poselib, ([1.0, 0.0, 0.0, 0.0], [0.0, np.inf, 0.0]), r"^t: expected 3 finite"),
        (Pose.from_poselib, ([1.0, 0.0, 0.0, 0.0],), r"^t: required"),
        (Pose.from_poselib, ([3.0, 0.0, 0.0, 0.0], [0.0, 0.0, 0.0]), r"^quaternion must be a unit"),
    ],
)
def test_pose_conversions_reject(fn, args: tuple, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        fn(*args)


# ------------------------------------------------------------------------------ CLI


@pytest.mark.parametrize(
    ("rows", "message"),
    [
        (
            ["A 0.1 0.2 1 2 -5", "B 0.1 0.2 0 1 -6", "C 0.2 -0.25 2 0.5 -5.5"],
            "image_points: points 1 and 2 coincide",
        ),
        (
            ["A 0.1 0.2 1 2 -5", "B -0.3 0.1 1 2 -5", "C 0.2 -0.25 2 0.5 -5.5"],
            "object_points: points 1 and 2 coincide",
        ),
        (
            [f"P{i} {0.1 * i} {0.03 * i} 1 2 3" for i in range(5)],
            "object_points: the points are collinear (or coincide): no resection",
        ),
    ],
)
def test_cli_degenerate_geometry(tmp_path: Path, rows: list[str], message: str) -> None:
    path = tmp_path / "degenerate.txt"
    path.write_text("\n".join(rows))
    err = io.StringIO()
    code = cli.main(
        ["solve", str(path), "--camera-constant", "1"], stdout=io.StringIO(), stderr=err
    )
    assert code == 2
    assert err.getvalue() == f"error: {path}: cannot solve: {message}\n"


# ------------------------------------------------------------ no valid solution: empty


def _orthogonal_rays_obtuse_triangle() -> tuple[np.ndarray, np.ndarray]:
    """Three mutually orthogonal rays (image points at radius √2, 120° apart, z = 1): eq. 12
    is linear in λ², λ1²|v1|² = (d12² + d13² − d23²)/2 < 0 for a triangle obtuse at point 1,
    so eq. 12 has no real solution at all."""
    t = 2 * np.pi * np.arange(3) / 3
    image = np.sqrt(2) * np.column_stack([np.cos(t), np.sin(t)])
    objects = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [-0.5, 1.0, 0.0]])
    return image, objects


def test_no_valid_solution_is_an_empty_result() -> None:
    image, objects = _orthogonal_rays_obtuse_triangle()
    v = np.column_stack([image, -np.ones(3)])
    assert np.abs(v @ v.T - np.diag(np.diag(v @ v.T))).max() < 1e-14  # rays orthogonal
    d2 = lambda i, j: float(np.sum((objects[i] - objects[j]) ** 2))  # noqa: E731
    assert d2(0, 1) + d2(0, 2) - d2(1, 2) < 0  # obtuse at point 1
    assert resection.p3p(image, objects, 1.0) == []
    res = resection.p3p_batch(image[None], objects[None], 1.0)
    assert not res.valid.any() and res.count.tolist() == [0]


@pytest.mark.needs("compiler")
@pytest.mark.slow
def test_c_export_no_valid_solution(tmp_path: Path) -> None:
    solve = c_export.load(c_export.build(tmp_path))
    image, objects = _orthogonal_rays_obtuse_triangle()
    assert len(solve(image, objects, 1.0)[0]) == 0


# ------------------------------------------------------------------ danger cylinder


def _look_at(centre: np.ndarray, target: np.ndarray) -> np.ndarray:
    """R (image → object) of a camera at ``centre`` whose axis (−z) points at ``target``."""
    f = (target - centre) / np.linalg.norm(target - centre)
    x = np.cross(f, [0.3, 1.0, 0.2])
    x /= np.linalg.norm(x)
    return np.column_stack([x, np.cross(-f, x), -f])


def cylinder_problem(delta: float):
    """Object points on the unit circle in Z = 0; the centre at radius 1 + δ above the circle,
    i.e. at distance δ from the danger cylinder (the cylinder through the points,
    perpendicular to their plane), looking at their centroid."""
    t = np.array([0.3, 2.1, 4.0])
    objects = np.column_stack([np.cos(t), np.sin(t), np.zeros(3)])
    centre = np.array([(1 + delta) * np.cos(1.0), (1 + delta) * np.sin(1.0), 2.0])
    r = _look_at(centre, objects.mean(axis=0))
    u = (objects - centre) @ r
    return -u[:, :2] / u[:, 2:], objects, r, centre


def reference_solutions(image: np.ndarray, objects: np.ndarray, n: int = 400_001) -> list:
    """Every positive solution (λ1, λ2, λ3) of eq. 12, independently of the solver: the law of
    cosines reduced to one unknown (the distance s1 along ray 1; s2, s3 from the triangles
    O P1 P2 and O P1 P3, both roots each), sign changes on an n-point grid, then each root
    refined to 50 digits by mpmath. Roots closer than the grid spacing can be missed (used
    here only where the merging pair is ≥ 1e-6 apart, where the count is checked)."""
    mp.mp.dps = 50
    v = [mp.matrix([mp.mpf(image[i][0]), mp.mpf(image[i][1]), -1]) for i in range(3)]
    e = [vi / mp.norm(vi) for vi in v]
    pts = [mp.matrix([mp.mpf(c) for c in objects[i]]) for i in range(3)]
    d12, d13, d23 = (mp.norm(pts[i] - pts[j]) for i, j in ((0, 1), (0, 2), (1, 2)))
    c12, c13, c23 = ((e[i].T * e[j])[0] for i, j in ((0, 1), (0, 2), (1, 2)))

    def branch(s1, b2, b3):
        s2 = s1 * c12 + b2 * mp.sqrt(max(d12**2 - s1**2 * (1 - c12**2), 0))
        s3 = s1 * c13 + b3 * mp.sqrt(max(d13**2 - s1**2 * (1 - c13**2), 0))
        return s2, s3, s2**2 + s3**2 - 2 * s2 * s3 * c23 - d23**2

    f12, f13, f23, g12, g13, g23 = (float(x) for x in (d12, d13, d23, c12, c13, c23))
    s = np.linspace(0.0, min(f12 / np.sqrt(1 - g12**2), f13 / np.sqrt(1 - g13**2)), n)[1:]
    r2 = np.sqrt(np.maximum(f12**2 - s**2 * (1 - g12**2), 0))
    r3 = np.sqrt(np.maximum(f13**2 - s**2 * (1 - g13**2), 0))
    out = []
    for b2 in (1, -1):
        for b3 in (1, -1):
            s2, s3 = s * g12 + b2 * r2, s * g13 + b3 * r3
            g = s2**2 + s3**2 - 2 * s2 * s3 * g23 - f23**2
            for k in np.nonzero(np.sign(g[:-1]) != np.sign(g[1:]))[0]:
                root = mp.findroot(
                    lambda x, b2=b2, b3=b3: branch(x, b2, b3)[2],
                    (mp.mpf(s[k]), mp.mpf(s[k + 1])),
                    solver="anderson",
                )
                t2, t3, _ = branch(root, b2, b3)
                if t2 > 0 and t3 > 0:
                    lam = (root / mp.norm(v[0]), t2 / mp.norm(v[1]), t3 / mp.norm(v[2]))
                    out.append(np.array([float(x) for x in lam]))
    return out


@pytest.mark.parametrize("delta", [1e-3, -1e-3, 1e-4, -1e-4, 1e-5, -1e-5, 1e-6])
def test_near_danger_cylinder_both_merging_solutions(delta: float) -> None:
    image, objects, r, centre = cylinder_problem(delta)
    ref = reference_solutions(image, objects)
    lam_true = -((objects - centre) @ r)[:, 2]
    pair = [lam for lam in ref if np.abs(lam - lam_true).max() < 1e-2 * (1 + 1e3 * abs(delta))]
    assert len(pair) == 2, "the reference must see the two merging solutions"
    poses = resection.p3p(image, objects, 1.0)
    assert len(poses) == len(ref)
    for lam in ref:
        err = min(np.abs(np.array(q.scales) - lam).max() / lam.max() for q in poses)
        assert err < 1e-8, (delta, lam, err)
    batch = resection.p3p_batch(image[None], objects[None], 1.0)
    assert batch.count[0] == len(ref)


def test_on_danger_cylinder_true_pose_found() -> None:
    image, objects, r, centre = cylinder_problem(0.0)
    poses = resection.p3p(image, objects, 1.0)
    err = min(
        max(np.abs(q.rotation - r).max(), np.linalg.norm(q.centre - centre) / 2.0) for q in poses
    )
    # a double root: the data determine the pose to O(√eps) only (measured 3.4e-7)
    assert err < 1e-6


def test_condition_is_finite_and_capped_where_the_pose_is_undetermined() -> None:
    # exactly singular Jacobians: centre on the danger cylinder (object points on a circle in
    # Z = 0, centre above the circle), and collinear object points; then finite poses near it
    t = np.array([0.3, 2.1, 4.0])
    circle = np.column_stack([np.cos(t), np.sin(t), np.zeros(3)])
    line = np.outer([0.0, 1.0, 2.5], [1.0, 0.5, 0.0])
    for objects in (circle, line):
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            got = condition(np.eye(3), np.array([1.0, 0.0, 3.0]), objects, 1.0)
        assert got == CONDITION_LIMIT
    image, objects, _, _ = cylinder_problem(0.0)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        conds = [q.condition for q in resection.p3p(image, objects, 1.0)]
    assert all(np.isfinite(c) and 1.0 <= c <= CONDITION_LIMIT for c in conds)
    assert max(conds) > 1e6  # the double root: ill-conditioned, reported as such
    near = [max(q.condition for q in resection.p3p(*cylinder_problem(d)[:2], 1.0))
            for d in (1e-2, 1e-4)]  # fmt: skip
    assert CONDITION_LIMIT > near[1] > near[0] > 1.0  # grows towards the cylinder


# --------------------------------------------------------------- 180° rotations


@pytest.mark.parametrize("axis", list(HALF_TURNS))
def test_exact_half_turn_recovered_to_full_accuracy(axis: str) -> None:
    r = HALF_TURNS[axis]
    image, objects, centre = rotated_problem(r)
    for solve in ("p3p", "batch"):
        if solve == "p3p":
            got = [(q.rotation, q.centre) for q in resection.p3p(image, objects, 1.0)]
        else:
            b = resection.p3p_batch(image[None], objects[None], 1.0)
            got = list(zip(b.rotation[0][b.valid[0]], b.centre[0][b.valid[0]], strict=True))
        err = min(max(np.abs(a - r).max(), np.abs(c - centre).max() / 5.0) for a, c in got)
        assert err < 1e-13, (axis, solve, err)
    best = min(resection.p3p(image, objects, 1.0), key=lambda q: np.abs(q.rotation - r).max())
    assert best.cayley is None  # undefined at a half turn, not huge or NaN


@pytest.mark.parametrize("k", range(1, 16))
def test_near_half_turn_recovered_to_full_accuracy(k: int) -> None:
    r = rotations.axis_angle_to_matrix([0.3, -0.5, 0.8], np.pi - 10.0**-k)
    image, objects, centre = rotated_problem(r)
    poses = resection.p3p(image, objects, 1.0)
    err_r = min(np.abs(q.rotation - r).max() for q in poses)
    err_c = min(np.abs(q.centre - centre).max() for q in poses)
    assert err_r < 1e-13, (k, err_r)
    assert err_c < 1e-12 * np.abs(centre).max(), (k, err_c)


@pytest.mark.parametrize("k", [1, 4, 8, 12, 15])
def test_near_half_turn_at_utm_coordinates(k: int) -> None:
    # object coordinates near 5e6 are resolved to one ulp = 9.3e-10: over rays of length ~5
    # the data fix the rotation to ~2e-10 only, and the centre to a few ulps
    r = rotations.axis_angle_to_matrix([0.3, -0.5, 0.8], np.pi - 10.0**-k)
    image, objects, centre = rotated_problem(r, centre=(5e5, 5e6, 300.0))
    poses = resection.p3p(image, objects, 1.0)
    ulp = np.spacing(5e6)
    err_r = min(np.abs(q.rotation - r).max() for q in poses)
    err_c = min(np.abs(q.centre - centre).max() for q in poses)
    assert err_r < 4 * ulp / np.min(BASE_DEPTH), (k, err_r)
    assert err_c < 8 * ulp, (k, err_c)


# ------------------------------- special configurations (regression tests for fixed gaps)


def _vertical_equal_depth():
    """A vertical photograph (R = I) of three points at equal depth (a plane parallel to the
    image plane): the image points (0, 1), (0.5, 0), (1, 0.5) scaled by tan 1, depth 1.
    Well conditioned (σ_min of the pose Jacobian 0.08); PoseLib's p3p finds it to 1e-15."""
    image = np.array([[0.0, 1.0], [0.5, 0.0], [1.0, 0.5]]) * np.tan(1.0)
    objects = np.column_stack([image, -np.ones(3)])
    return image, objects, np.eye(3), np.zeros(3)


def test_vertical_view_of_points_at_equal_depth() -> None:
    image, objects, r, _ = _vertical_equal_depth()
    poses = resection.p3p(image, objects, 1.0)
    err = min((np.abs(q.rotation - r).max() for q in poses), default=np.inf)
    assert err < 1e-12


#: Views with points 1 and 2 at equal depth (λ1 = λ2) along a principal direction, found by
#: tests/test_properties.py (regime "special"): (image, objects, true R); true X0 = 0, z = 1.
#: PoseLib's p3p finds the true pose to < 1e-13 in each (test below). Two solutions share
#: u = λ2/λ1 = 1 there, where the back-substitution of λ2 is 0/0: regression tests.
EQUAL_DEPTH_CASES = {
    "vertical_third_point_at_principal_point": (
        [[-2.2150806436303583, 0.8820121600667765], [-1.9698146115799708, 0.49224436500118895],
         [0.0, 0.0]],
        [[-1880.4890134610234, 748.7827504222371, -848.9483301064095],
         [-1672.2708251200218, 417.89003167204925, -848.9483301064095],
         [0.0, 0.0, -1273.4224951596143]],
        np.eye(3).tolist(),
    ),
    "vertical_points_1_2_on_the_y_axis": (
        [[0.0, 0.3062409298560379], [0.0, 0.23253608500416703], [-0.08621948856868937, 0.0]],
        [[0.0, 3.062409298560379, -10.0], [0.0, 2.3253608500416703, -10.0],
         [-0.9886937741447857, 0.0, -11.4671728]],
        np.eye(3).tolist(),
    ),
    "half_turn_about_x_all_at_equal_depth": (
        [[0.467095328435831, 0.28682020927248963], [2.5255200877011754e-106, 0.5837739807850485],
         [0.4465697237838838, 2.4197058668104465e-31]],
        [[0.08723259312162347, -0.053565234099646, 0.1867554390101295],
         [1.8792067410074976e-14, -0.10902296606420267, 0.1867554390101295],
         [0.08339932481389149, 1.4352501423128674e-14, 0.1867554390101295]],
        [[1.0, 1.7236797060729842e-13, -1.0554494173987653e-29],
         [1.7236797060729842e-13, -1.0, 1.2246467991473532e-16],
         [1.0554494173987653e-29, -1.2246467991473532e-16, -1.0]],
    ),
}  # fmt: skip


def _pose_error(pose: Pose, objects, rotation) -> float:
    """Error against the true pose (R, X0 = 0); centre relative to the mean range."""
    scale = np.linalg.norm(objects, axis=1).mean()
    return max(np.abs(pose.rotation - rotation).max(), np.abs(pose.centre).max() / scale)


def _poselib_error(image, objects, rotation) -> float:
    require("poselib")
    import poselib

    v = np.column_stack([image, -np.ones(len(image))]) @ np.diag([1.0, -1.0, -1.0])
    bearings = list(v / np.linalg.norm(v, axis=1)[:, None])
    poses = [Pose.from_poselib(s) for s in poselib.p3p(bearings, list(np.asarray(objects)))]
    return min((_pose_error(q, objects, rotation) for q in poses), default=np.inf)


@pytest.mark.parametrize("case", list(EQUAL_DEPTH_CASES))
def test_equal_depth_cases_are_solved_by_poselib(case: str) -> None:
    image, objects, rotation = (np.array(a) for a in EQUAL_DEPTH_CASES[case])
    assert _poselib_error(image, objects, rotation) < 1e-12


@pytest.mark.parametrize(
    "case",
    [
        pytest.param("vertical_third_point_at_principal_point"),
        pytest.param("vertical_points_1_2_on_the_y_axis"),
        pytest.param("half_turn_about_x_all_at_equal_depth"),
    ],
)
def test_equal_depth_cases(case: str) -> None:
    image, objects, rotation = (np.array(a) for a in EQUAL_DEPTH_CASES[case])
    poses = resection.p3p(image, objects, 1.0)
    assert min((_pose_error(q, objects, rotation) for q in poses), default=np.inf) < 1e-9


def test_vertical_view_is_solved_by_poselib() -> (
    None
):  # the gap above is the solver's, not the data's
    require("poselib")
    import poselib

    image, objects, r, _ = _vertical_equal_depth()
    v = np.column_stack([image, -np.ones(3)]) @ np.diag([1.0, -1.0, -1.0])
    bearings = list(v / np.linalg.norm(v, axis=1)[:, None])
    poses = [Pose.from_poselib(s) for s in poselib.p3p(bearings, list(objects))]
    assert min(np.abs(q.rotation - r).max() for q in poses) < 1e-14


def _coplanar_rays_with_a_point_at_a_solution_centre():
    """Collinear image points (coplanar rays) such that a second root of eq. 12 has λ2 = 0
    exactly: object point 2 lies on the circle through the centre and points 1 and 3, so it
    sees them under the same angle as the centre does. That root puts point 2 AT the
    projection centre (not imaged, λ2 = 0): not a physically valid solution."""
    t = np.tan(0.5)
    u = np.array([[0.0, 0.0, -1.0], [t, 0.0, -2.0], [t, 0.0, -1.0]])  # camera frame, R = I
    image = -u[:, :2] / u[:, 2:]
    return image, u, np.eye(3), np.zeros(3)


def test_no_solution_with_an_object_point_at_the_centre() -> None:
    image, objects, r, _ = _coplanar_rays_with_a_point_at_a_solution_centre()
    poses = resection.p3p(image, objects, 1.0)
    assert min(np.abs(q.rotation - r).max() for q in poses) < 1e-14  # the true pose is there
    for q in poses:
        lam = -((objects - q.centre) @ q.rotation)[:, 2]
        assert lam.min() > 1e-8 * lam.max(), f"object point at the centre: λ = {lam}"


@pytest.mark.parametrize("case", list(BACKWARD_CASES))
def test_every_returned_pose_reprojects(case: str) -> None:
    image, objects = (np.array(a) for a in BACKWARD_CASES[case])
    poses = resection.p3p(image, objects, 1.0)
    assert poses
    for q in poses:
        angle = reprojection_angles(q.rotation, q.centre, image, objects)
        assert angle.max() <= 1e-9, angle


def _scaled_solutions(s: float):
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # an overflow warning is not an answer
        return resection.p3p(IMAGE, OBJECTS * s, 1.0)


@pytest.mark.parametrize("s", [1e-3, 1e-1, 1e3, 1e6])
def test_similarity_invariance(s: float) -> None:
    # the problem is similarity-invariant: scaling the object scales the centre, keeps R
    ref = resection.p3p(IMAGE, OBJECTS, 1.0)
    got = _scaled_solutions(s)
    assert len(got) == len(ref) >= 1
    for q, r in zip(got, ref, strict=True):
        assert np.abs(q.rotation - r.rotation).max() < 1e-13
        assert np.abs(q.centre / s - r.centre).max() < 1e-13 * np.abs(r.centre).max()


@pytest.mark.parametrize("s", [1e-100, 1e100, 1e200])
def test_similarity_invariance_at_extreme_scales(s: float) -> None:
    ref = resection.p3p(IMAGE, OBJECTS, 1.0)
    got = _scaled_solutions(s)
    assert len(got) == len(ref)
    for q, r in zip(got, ref, strict=True):
        assert np.abs(q.centre / s - r.centre).max() < 1e-13 * np.abs(r.centre).max()


def test_coordinates_near_the_float_limit() -> None:
    """Objects scaled by 1e300 and shifted by 6.5e307 (a similarity: the same rays): both
    backends find the same poses, scaled (the centroid is summed from thirds, no overflow)."""
    reference = resection.p3p(IMAGE, OBJECTS, 1.0)
    poses = resection.p3p(IMAGE, OBJECTS * 1e300 + 6.5e307, 1.0)
    assert len(poses) == len(reference) >= 1
    for pose, ref in zip(poses, reference, strict=True):
        assert np.allclose(pose.rotation, ref.rotation, atol=1e-9)
        assert np.allclose((pose.centre - 6.5e307) / 1e300, ref.centre, atol=1e-9)
