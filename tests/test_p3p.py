"""resection.p3p / p3p_batch: ground truth, 50-digit mpmath references, the 180° remedy, peers
(PoseLib, OpenCV), conventions and input validation."""

from __future__ import annotations

import json
from pathlib import Path

import mpmath as mp
import numpy as np
import pytest
from helpers import examples
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

import resection
from resection import P3POptions, rotations
from resection.bench import (
    Problems,
    aerial_protocol,
    centre_error,
    half_turn_problem,
    matched_errors,
    poselib_protocol,
    rotation_error,
)
from resection.pose import AXIS_FLIP, Pose

#: every test here runs on both backends (tests/conftest.py)
pytestmark = pytest.mark.usefixtures("both_backends")


def _found(prob: Problems, res) -> tuple[np.ndarray, np.ndarray]:
    err = matched_errors(res, prob)  # NaN where the ground truth is not among the solutions
    return np.isfinite(err), err


@pytest.mark.slow
def test_ground_truth_found_poselib_protocol() -> None:
    prob = poselib_protocol(20_000, np.random.default_rng(11))
    res = resection.p3p_batch(prob.image, prob.objects, prob.camera_constant)
    found, err = _found(prob, res)
    assert found.all(), f"missed {np.count_nonzero(~found)}"
    assert np.median(err) < 2e-15
    assert np.percentile(err, 99) < 1e-12
    # ordering: valid solutions first, by increasing λ1
    lam1 = np.where(res.valid, res.scales[..., 0], 1e300)
    assert np.all(np.diff(lam1, axis=1) >= 0)
    assert np.all(res.valid[:, :-1] | ~res.valid[:, 1:])


def test_ground_truth_found_aerial_protocol() -> None:
    prob = aerial_protocol(5_000, np.random.default_rng(12))
    res = resection.p3p_batch(prob.image, prob.objects, prob.camera_constant)
    found, err = _found(prob, res)
    assert found.mean() >= 0.999
    assert np.median(err[found]) < 1e-10


def _reference(image, objects, z, lam_start):
    """50-digit reference pose from a starting λ: Newton (mpmath.findroot) on the law of cosines
    (eq. 12) written here directly, rotation from orthonormal frames (not the Cayley route)."""
    mp.mp.dps = 50
    v = [[mp.mpf(image[i][0]), mp.mpf(image[i][1]), -mp.mpf(z)] for i in range(3)]
    X = [[mp.mpf(c) for c in objects[i]] for i in range(3)]
    pairs = ((0, 1), (1, 2), (2, 0))

    def dot(a, b):
        return sum(x * y for x, y in zip(a, b, strict=True))

    def sub(a, b):
        return [x - y for x, y in zip(a, b, strict=True)]

    def system(*lam):
        out = []
        for i, j in pairs:
            d = sub([lam[i] * c for c in v[i]], [lam[j] * c for c in v[j]])
            out.append(dot(d, d) - dot(sub(X[i], X[j]), sub(X[i], X[j])))
        return out

    lam = mp.findroot(system, [mp.mpf(x) for x in lam_start])
    p = [[lam[i] * c for c in v[i]] for i in range(3)]

    def frame(a0, a1, a2):
        e1, e2 = sub(a1, a0), sub(a2, a0)
        n1 = mp.sqrt(dot(e1, e1))
        e1 = [c / n1 for c in e1]
        e3 = [
            e1[1] * e2[2] - e1[2] * e2[1],
            e1[2] * e2[0] - e1[0] * e2[2],
            e1[0] * e2[1] - e1[1] * e2[0],
        ]
        n3 = mp.sqrt(dot(e3, e3))
        e3 = [c / n3 for c in e3]
        e2 = [
            e3[1] * e1[2] - e3[2] * e1[1],
            e3[2] * e1[0] - e3[0] * e1[2],
            e3[0] * e1[1] - e3[1] * e1[0],
        ]
        return mp.matrix([e1, e2, e3]).T

    r = frame(*X) * frame(*p).T
    centre = [
        sum(X[i][m] - sum(r[m, n] * p[i][n] for n in range(3)) for i in range(3)) / 3
        for m in range(3)
    ]
    return (
        np.array([[float(r[m, n]) for n in range(3)] for m in range(3)]),
        np.array([float(c) for c in centre]),
        np.array([float(x) for x in lam]),
    )


@pytest.mark.slow
def test_against_mpmath_50_digit_references() -> None:
    prob = poselib_protocol(40, np.random.default_rng(13))
    errors = []
    for i in range(len(prob)):
        poses = resection.p3p(prob.image[i], prob.objects[i], 1.0)
        assert poses
        for pose in poses:
            r_ref, c_ref, lam_ref = _reference(prob.image[i], prob.objects[i], 1.0, pose.scales)
            assert np.allclose(pose.scales, lam_ref, rtol=1e-9)
            errors.append(float(rotation_error(pose.rotation, r_ref)))
            assert centre_error(pose.centre, c_ref, prob.objects[i]) < 1e-9
    assert np.median(errors) < 2e-15
    assert max(errors) < 1e-10


@pytest.mark.parametrize("delta", [0.0, 1e-12, 1e-9, 1e-6, 1e-3, 0.1, 1.0])
def test_rotation_accurate_near_half_turn(delta: float) -> None:
    for seed in range(5):
        prob = half_turn_problem(delta, seed)
        res = resection.p3p_batch(prob.image, prob.objects, prob.camera_constant)
        found, err = _found(prob, res)
        assert found[0]
        assert err[0] < 5e-13, (delta, seed, err[0])


def test_remedy_matters_near_half_turn() -> None:
    prob = half_turn_problem(1e-6, 0)
    args = (prob.image, prob.objects, prob.camera_constant)
    # the remedy belongs to the Cayley route (numpy backend only)
    res = resection.p3p_batch(*args, backend="numpy", options=P3POptions(rotation="cayley"))
    with_remedy = _found(prob, res)[1][0]
    plain = P3POptions(rotation="cayley", half_turn_remedy=False, backward_tolerance=np.inf)
    res = resection.p3p_batch(*args, backend="numpy", options=plain)  # no triad rescue either
    without = _found(prob, res)[1][0]
    assert with_remedy < 1e-13
    # the plain Cayley route loses digits near 180° (or the solution: NaN, also not <=)
    assert not without <= 1e3 * with_remedy


def test_single_equals_batch_and_principal_point() -> None:
    prob = poselib_protocol(50, np.random.default_rng(14))
    pp = np.array([0.3, -0.2])
    res = resection.p3p_batch(prob.image + pp, prob.objects, 1.0, pp)
    for i in range(len(prob)):
        poses = resection.p3p(prob.image[i] + pp, prob.objects[i], 1.0, principal_point=pp)
        assert len(poses) == res.count[i]
        for j, pose in enumerate(poses):
            assert np.allclose(pose.rotation, res.rotation[i, j], atol=1e-12)
            assert np.allclose(pose.centre, res.centre[i, j], atol=1e-12)
            assert pose.scales is not None and pose.scales[0] == res.scales[i, j, 0]
        lam1 = [p.scales[0] for p in poses]
        assert lam1 == sorted(lam1)


def test_scales_satisfy_eq1() -> None:
    prob = aerial_protocol(20, np.random.default_rng(15))
    for i in range(len(prob)):
        z = prob.camera_constant[i]
        for pose in resection.p3p(prob.image[i], prob.objects[i], z):
            v = np.concatenate([prob.image[i], -z * np.ones((3, 1))], axis=1)
            model = pose.centre + np.array(pose.scales)[:, None] * (v @ pose.rotation.T)
            assert np.allclose(model, prob.objects[i], rtol=0, atol=1e-6)
            assert np.allclose(pose.rotation.T @ pose.rotation, np.eye(3), atol=1e-14)
            assert np.linalg.det(pose.rotation) > 0


# ------------------------------------------------------------------------------------ peers


def _match(ours: list[tuple[np.ndarray, np.ndarray]], theirs, objects) -> bool:
    if len(ours) != len(theirs):
        return False
    for r, c in theirs:
        if not any(
            rotation_error(r, r2) < 1e-6 and centre_error(c, c2, objects) < 1e-6 for r2, c2 in ours
        ):
            return False
    return True


@pytest.mark.slow
@pytest.mark.needs("poselib")
def test_same_solution_sets_as_poselib() -> None:
    import poselib

    prob = poselib_protocol(10_000, np.random.default_rng(16))
    res = resection.p3p_batch(prob.image, prob.objects, prob.camera_constant)
    x = prob.bearings()
    differ = 0
    for i in range(len(prob)):
        theirs = [
            (p.rotation, p.centre)
            for p in map(Pose.from_poselib, poselib.p3p(x[i], prob.objects[i]))
        ]
        ours = [(res.rotation[i, j], res.centre[i, j]) for j in range(res.count[i])]
        differ += not _match(ours, theirs, prob.objects[i])
    assert differ <= 2, f"{differ} of {len(prob)} problems with different solution sets"


@pytest.mark.slow
@pytest.mark.needs("cv2")
def test_same_solution_sets_as_opencv() -> None:
    import cv2

    prob = poselib_protocol(2_000, np.random.default_rng(17))
    res = resection.p3p_batch(prob.image, prob.objects, prob.camera_constant)
    img = prob.normalised_image()
    differ = 0
    for i in range(len(prob)):
        _, rvecs, tvecs = cv2.solveP3P(
            prob.objects[i], img[i], np.eye(3), None, flags=cv2.SOLVEPNP_P3P
        )
        theirs = [
            (p.rotation, p.centre)
            for p in (Pose.from_opencv(r, t) for r, t in zip(rvecs, tvecs, strict=True))
        ]
        ours = [(res.rotation[i, j], res.centre[i, j]) for j in range(res.count[i])]
        differ += not _match(ours, theirs, prob.objects[i])
    assert differ <= 1, f"{differ} of {len(prob)} problems with different solution sets"


@pytest.mark.needs("cv2")
def test_opencv_and_poselib_conventions() -> None:
    import cv2

    prob = poselib_protocol(20, np.random.default_rng(18))
    for i in range(len(prob)):
        pose = Pose(prob.rotation[i], prob.centre[i])
        rvec, tvec = pose.to_opencv()
        proj, _ = cv2.projectPoints(prob.objects[i], rvec, tvec, np.eye(3), None)
        assert np.allclose(proj.reshape(3, 2), prob.normalised_image()[i], atol=1e-12)
        back = Pose.from_opencv(rvec, tvec)
        assert np.allclose(back.rotation, pose.rotation, atol=1e-14)
        assert np.allclose(back.centre, pose.centre, atol=1e-12)
        q, t = pose.to_poselib()
        cam = rotations.quaternion_to_matrix(q) @ prob.objects[i].T + t[:, None]  # x_cam = R X + t
        cam /= np.linalg.norm(cam, axis=0)
        assert np.allclose(cam.T, prob.bearings()[i], atol=1e-12)
        back = Pose.from_poselib(q, t)
        assert np.allclose(back.rotation, pose.rotation, atol=1e-14)
        assert np.allclose(pose.camera_rotation(), AXIS_FLIP @ pose.rotation.T)


def test_pose_rotation_conversions() -> None:
    prob = aerial_protocol(10, np.random.default_rng(19))
    for i in range(len(prob)):
        pose = Pose(prob.rotation[i], prob.centre[i])
        assert np.allclose(
            rotations.quaternion_to_matrix(pose.quaternion), pose.rotation, atol=1e-14
        )
        assert np.allclose(rotations.opk_to_matrix(pose.opk), pose.rotation, atol=1e-14)
        abc = pose.cayley
        assert abc is not None
        assert np.allclose(rotations.cayley_to_matrix(abc), pose.rotation, atol=1e-12)
    half = Pose(np.diag([1.0, -1.0, -1.0]), np.zeros(3))
    assert half.cayley is None  # undefined at 180°


# ------------------------------------------------------------------------------- validation

GOOD_IMAGE = np.array([[0.1, 0.2], [-0.3, 0.1], [0.2, -0.25]])
GOOD_OBJECT = np.array([[1.0, 2.0, -5.0], [0.0, 1.0, -6.0], [2.0, 0.5, -5.5]])


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"image_points": np.zeros((2, 2))}, "image_points: expected shape"),
        ({"object_points": np.zeros((3, 2))}, "object_points: expected shape"),
        ({"image_points": [[0.1, np.nan], [0, 1], [1, 0]]}, "image_points: contains non-finite"),
        ({"object_points": np.full((3, 3), np.inf)}, "object_points: contains non-finite"),
        ({"camera_constant": 0.0}, "camera_constant: must be positive"),
        ({"camera_constant": -1.0}, "camera_constant: must be positive"),
        ({"camera_constant": np.nan}, "camera_constant: contains non-finite"),
        ({"principal_point": (0.0,)}, "principal_point: expected shape"),
        ({"image_points": [[0.1, 0.2], [0.1, 0.2], [0.2, -0.2]]}, "image_points: points 1 and 2"),
        (
            {"object_points": [[0, 0, 0], [1, 1, 1], [2, 2, 2]]},
            "object_points: the three points are collinear",
        ),
        ({"object_points": "abc"}, "object_points: not a real array"),
    ],
)
def test_bad_input_raises_value_error_naming_the_argument(kwargs, message) -> None:
    args = {"image_points": GOOD_IMAGE, "object_points": GOOD_OBJECT, "camera_constant": 1.0}
    args.update(kwargs)
    with pytest.raises(ValueError, match=message):
        resection.p3p(**args)


def test_batch_validation() -> None:
    with pytest.raises(ValueError, match="object_points: expected shape"):
        resection.p3p_batch(np.zeros((4, 3, 2)), np.zeros((5, 3, 3)), 1.0)
    with pytest.raises(ValueError, match="camera_constant: must be positive"):
        resection.p3p_batch(np.zeros((2, 3, 2)), np.zeros((2, 3, 3)), [1.0, 0.0])
    with pytest.raises(ValueError, match="principal_point: expected shape"):
        resection.p3p_batch(np.zeros((2, 3, 2)), np.zeros((2, 3, 3)), 1.0, np.zeros(3))
    # a degenerate problem in a batch has no solution (no exception, no NaN)
    res = resection.p3p_batch(np.zeros((1, 3, 2)), np.zeros((1, 3, 3)), 1.0)
    assert not res.valid.any() and np.all(res.rotation == 0)


@settings(max_examples=examples(200), deadline=None)
@given(
    image=arrays(np.float64, (3, 2), elements=st.floats(-2, 2)),
    objects=arrays(np.float64, (3, 3), elements=st.floats(-10, 10)),
    z=st.floats(0.01, 10),
)
@pytest.mark.slow
def test_never_a_nan_pose(image, objects, z) -> None:
    res = resection.p3p_batch(image[None], objects[None], z)
    assert np.all(np.isfinite(res.rotation)) and np.all(np.isfinite(res.centre))
    for j in range(res.count[0]):
        r = res.rotation[0, j]
        assert np.allclose(r.T @ r, np.eye(3), atol=1e-9)
        assert np.all(res.scales[0, j] > 0)


# ------------------------------------------------------------- condition and backward error


def _tangents(rotation: np.ndarray, centre: np.ndarray, objects: np.ndarray) -> np.ndarray:
    u = (objects - centre) @ rotation  # camera frame (eq. 1): image tangents −u_xy / u_z
    return (-u[:, :2] / u[:, 2:]).reshape(-1)


def _fd_condition(pose: Pose, objects: np.ndarray, h: float = 1e-6) -> float:
    """1/σ_min of the tangent Jacobian by central differences (independent of the kernel)."""
    d = float(np.mean(np.linalg.norm(objects - pose.centre, axis=1)))
    cols = []
    for k in range(6):
        step = np.zeros(6)
        step[k] = h
        plus, minus = (
            _tangents(
                pose.rotation @ rotations.axis_angle_to_matrix(np.eye(3)[k], sgn * h)
                if k < 3
                else pose.rotation,
                pose.centre + sgn * d * step[3:],
                objects,
            )
            for sgn in (1.0, -1.0)
        )
        cols.append((plus - minus) / (2 * h))
    return 1.0 / np.linalg.svd(np.column_stack(cols), compute_uv=False)[-1]


def test_condition_matches_finite_differences() -> None:
    prob = poselib_protocol(5, np.random.default_rng(21))
    for i in range(5):
        poses = resection.p3p(prob.image[i], prob.objects[i], prob.camera_constant[i])
        assert poses
        for q in poses:
            assert 1.0 <= q.condition < 1e6
            ref = _fd_condition(q, prob.objects[i])
            assert abs(q.condition / ref - 1) < 1e-6, (q.condition, ref)


def test_condition_does_not_follow_a_reused_input_array() -> None:
    # Pose.condition is computed when first read, from the problem kept in the Pose: a caller
    # that overwrites its object array in between must not change it
    prob = poselib_protocol(2, np.random.default_rng(22))
    objects = prob.objects[0].copy()
    poses = resection.p3p(prob.image[0], objects, prob.camera_constant[0])
    assert poses
    objects[:] = prob.objects[1]
    for q in poses:
        assert abs(q.condition / _fd_condition(q, prob.objects[0]) - 1) < 1e-6


def test_condition_grows_towards_degeneracy() -> None:
    # object points on a circle in Z = 0; centre at height 3 over a point at distance ρ from
    # the axis of the circle's cylinder (ρ = 1: on the danger cylinder) — R = I looks down −Z
    t = np.array([0.3, 2.1, 4.0])
    objects = np.column_stack([np.cos(t), np.sin(t), np.zeros(3)])
    found = {}
    for rho in (0.0, 0.9, 0.999, 0.99999):
        centre = np.array([rho, 0.0, 3.0])
        u = objects - centre
        image = -u[:, :2] / u[:, 2:]
        poses = resection.p3p(image, objects, 1.0)
        q = min(poses, key=lambda q: np.abs(q.rotation - np.eye(3)).max())
        assert np.abs(q.rotation - np.eye(3)).max() < 1e-6
        found[rho] = q.condition
    assert found[0.0] < 100 < found[0.999] < found[0.99999]
    assert found[0.99999] > 1e3 * found[0.0]


@pytest.mark.slow
def test_near_collinear_poses_reproject() -> None:
    # third object point 1e-6 .. 1e-12 off the line of the others: eq. 13 alone reprojects at
    # ~1e-8 rad here; every returned pose must reproject to 1e-10 rad (triad, backward check)
    rng = np.random.default_rng(5)
    for off in (1e-6, 1e-9, 1e-12):
        for _ in range(20):
            r = rotations.axis_angle_to_matrix(rng.normal(size=3), rng.uniform(0, np.pi))
            u = np.column_stack([rng.uniform(-0.5, 0.5, (3, 2)), -np.ones(3)])
            u *= rng.uniform(1, 3, 3)[:, None]
            d = u[1] - u[0]
            side = np.cross(d, u[0] + u[1])
            u[2] = u[0] + 0.4 * d + off * np.linalg.norm(d) * side / np.linalg.norm(side)
            objects = u @ r.T + rng.normal(size=3)
            image = -u[:, :2] / u[:, 2:]
            v = np.column_stack([image, -np.ones(3)])
            try:
                poses = resection.p3p(image, objects, 1.0)
            except ValueError as exc:
                assert off <= 1e-12 and "collinear" in str(exc)
                continue
            for q in poses:
                w = (objects - q.centre) @ q.rotation
                angle = np.linalg.norm(np.cross(w, v), axis=1) / np.sum(w * v, axis=1)
                assert angle.max() < 1e-10, (off, angle)
                assert q.condition > 1e3  # near collinear: the pose is poorly determined


@pytest.mark.slow
def test_points_1_and_3_at_equal_depth(tmp_path) -> None:
    # λ1 = λ3: two solutions share the root v = λ3/λ1 = 1 of the eliminant (a near-double
    # root in floating point), where the back-substitution of λ2 is 0/0; found by a survey of
    # tests/test_properties.py's "special" regime (z = 2.096515520581146; R: 3 rad about Z)
    image = [
        [0.02657787957294994, 5.849497421339792e-17],
        [0.12153108059544486, 0.026577879572949936],
        [5.849497421339792e-17, 0.12153108059544486],
    ]
    objects = [
        [-0.013606134594156893, 0.0019395074510003764, -1.0841281277744752],
        [-0.05917701407638175, -0.00436983852000181, -1.0],
        [-0.008868669740790572, -0.06221595802691109, -1.0841281277744752],
    ]
    rotation = rotations.axis_angle_to_matrix([0.0, 0.0, 1.0], 3.0)  # fmt: skip
    for solve in (resection.p3p, _c_solver(tmp_path)):
        if solve is None:
            continue
        found = solve(np.array(image), np.array(objects), 2.096515520581146)
        rots = [q.rotation for q in found] if solve is resection.p3p else list(found[0])
        assert min(np.abs(r - rotation).max() for r in rots) < 1e-12


def _c_solver(tmp_path):
    from resection import c_export

    if c_export.compiler() is None:
        return None  # no C compiler: only the numpy solver is checked
    return c_export.load(c_export.build(tmp_path))


def test_threads_give_the_same_result(both_backends: str) -> None:
    prob = poselib_protocol(2000, np.random.default_rng(21))
    one = resection.p3p_batch(prob.image, prob.objects, 1.0)
    if both_backends == "numpy":
        with pytest.raises(ValueError, match=r"^threads: the numpy backend"):
            resection.p3p_batch(prob.image, prob.objects, 1.0, threads=2)
        return
    two = resection.p3p_batch(prob.image, prob.objects, 1.0, threads=2)
    for a, b in zip(
        (one.rotation, one.centre, one.scales, one.valid),
        (two.rotation, two.centre, two.scales, two.valid),
        strict=True,
    ):
        assert np.array_equal(a, b)
    for bad in (0, -1, 1.5, True, "2"):
        with pytest.raises(ValueError, match=r"^threads: must be a positive integer"):
            resection.p3p_batch(prob.image, prob.objects, 1.0, threads=bad)


def test_clustered_roots_of_the_aerial_protocol() -> None:
    """Regression: true solutions that the float64 eliminant shows as near-real complex pairs
    (tests/data/near_double_roots.json) are found, to 1e-9, on both backends."""
    data = json.loads((Path(__file__).parent / "data" / "near_double_roots.json").read_text())
    for case in data["cases"]:
        res = resection.p3p_batch(
            np.array(case["image"])[None], np.array(case["objects"])[None], case["camera_constant"]
        )
        prob = Problems(
            np.array(case["image"])[None],
            np.array(case["objects"])[None],
            np.array([case["camera_constant"]]),
            np.array(case["rotation"])[None],
            np.array(case["centre"])[None],
        )
        found, err = _found(prob, res)
        assert found[0], case["origin"]
        assert err[0] < 1e-9, (case["origin"], err[0])
