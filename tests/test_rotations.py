"""The numeric rotation conversions (resection.rotations) against independent references.

References: the symbolic forms of derivations.cayley (lambdified here, never in the
runtime), exact rationals, mpmath at 50 digits, OpenCV's Rodrigues and Wolf & Dewitt's
printed ω-φ-κ matrix.
"""

from __future__ import annotations

import cv2
import mpmath as mp
import numpy as np
import pytest
import sympy as sp
from helpers import dewitt_m, examples
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from derivations import cayley as C
from derivations.configurations import rational_configuration
from derivations.symbols import a, b, c
from resection import rotations as rot

RNG_SEED = 20240611


def random_quaternions(n: int, seed: int = RNG_SEED) -> np.ndarray:
    q = np.random.default_rng(seed).normal(size=(n, 4))
    return q / np.linalg.norm(q, axis=-1, keepdims=True)


def random_rotations(n: int, seed: int = RNG_SEED) -> np.ndarray:
    return rot.quaternion_to_matrix(random_quaternions(n, seed))


def same_rotation_quaternion(p: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Distance between quaternions up to the sign ambiguity q ≡ −q."""
    return np.minimum(np.abs(p - q).max(axis=-1), np.abs(p + q).max(axis=-1))


# --- against the symbolic forms ----------------------------------------------------------

symbolic_cayley = sp.lambdify((a, b, c), C.rotation_matrix(), "numpy")
symbolic_quaternion = sp.lambdify((C.q0, C.q1, C.q2, C.q3), C.quaternion_rotation(), "numpy")
symbolic_rodrigues = sp.lambdify((C.n1, C.n2, C.n3, C.sin_t, C.cos_t), C.rodrigues(), "numpy")


def test_cayley_matches_symbolic_eq2() -> None:
    params = np.random.default_rng(1).normal(scale=2.0, size=(50, 3))
    numeric = rot.cayley_to_matrix(params)
    for p, r in zip(params, numeric, strict=True):
        np.testing.assert_allclose(r, symbolic_cayley(*p), rtol=0, atol=1e-15)


def test_skew_matches_symbolic_eq3() -> None:
    v = np.array([0.3, -1.2, 2.5])
    np.testing.assert_array_equal(rot.skew(v), np.array(C.skew(*v), dtype=float))
    np.testing.assert_allclose(rot.skew(v) @ [1.0, 2.0, 3.0], np.cross(v, [1.0, 2.0, 3.0]))


def test_quaternion_matches_symbolic_conjugation() -> None:
    for q in random_quaternions(30):
        np.testing.assert_allclose(
            rot.quaternion_to_matrix(q), symbolic_quaternion(*q), rtol=0, atol=1e-15
        )


def test_axis_angle_matches_symbolic_rodrigues_and_opencv() -> None:
    rng = np.random.default_rng(2)
    axes = rng.normal(size=(30, 3))
    axes /= np.linalg.norm(axes, axis=-1, keepdims=True)
    angles = rng.uniform(0.0, 3.0, size=30)
    numeric = rot.axis_angle_to_matrix(axes, angles)
    for n, t, r in zip(axes, angles, numeric, strict=True):
        np.testing.assert_allclose(r, symbolic_rodrigues(*n, np.sin(t), np.cos(t)), atol=1e-15)
        opencv, _ = cv2.Rodrigues(n * t)
        np.testing.assert_allclose(r, opencv, atol=1e-14)


@pytest.mark.parametrize("seed", range(6))
def test_exact_rational_rotations(seed: int) -> None:
    cfg = rational_configuration(seed)
    exact = np.array(cfg.rotation.evalf(30), dtype=float)  # rounded once
    params = np.array(cfg.cayley, dtype=float)
    np.testing.assert_allclose(rot.cayley_to_matrix(params), exact, rtol=0, atol=2e-16 * 4)
    np.testing.assert_allclose(rot.matrix_to_cayley(exact), params, rtol=0, atol=1e-15)


def test_tan_half_angle_and_quaternion_ratio() -> None:
    rng = np.random.default_rng(3)
    axes = rng.normal(size=(20, 3))
    axes /= np.linalg.norm(axes, axis=-1, keepdims=True)
    angles = rng.uniform(0.0, 3.1, size=20)
    r = rot.axis_angle_to_matrix(axes, angles)
    np.testing.assert_allclose(
        rot.matrix_to_cayley(r), np.tan(angles / 2)[:, None] * axes, rtol=1e-13, atol=1e-15
    )
    q = rot.matrix_to_quaternion(r)
    np.testing.assert_allclose(rot.quaternion_to_cayley(q), q[:, 1:] / q[:, :1], rtol=1e-15, atol=0)
    np.testing.assert_allclose(rot.cayley_to_quaternion(rot.matrix_to_cayley(r)), q, atol=1e-14)


def test_cayley_matrix_equals_quaternion_matrix() -> None:
    params = np.random.default_rng(4).normal(scale=3.0, size=(100, 3))
    q = rot.cayley_to_quaternion(params)
    np.testing.assert_allclose(rot.quaternion_to_matrix(q), rot.cayley_to_matrix(params), atol=0)
    np.testing.assert_allclose(q[:, 1:] / q[:, :1], params, rtol=1e-14)
    assert np.all(q[:, 0] > 0)


# --- ω-φ-κ convention -----------------------------------------------------------------------


def test_opk_is_transpose_of_wolf_dewitt_m() -> None:
    rng = np.random.default_rng(5)
    for omega, phi, kappa in rng.uniform(-3.0, 3.0, size=(20, 3)):
        r = rot.opk_to_matrix([omega, phi, kappa])
        np.testing.assert_allclose(r.T, dewitt_m(omega, phi, kappa), atol=1e-15)


def test_opk_elementary_senses() -> None:
    t = 0.4
    ct, st_ = np.cos(t), np.sin(t)
    # Each angle alone turns counter-clockwise about its own axis (right-handed).
    np.testing.assert_allclose(rot.opk_to_matrix([t, 0, 0]) @ [0, 1, 0], [0, ct, st_])
    np.testing.assert_allclose(rot.opk_to_matrix([0, t, 0]) @ [0, 0, 1], [st_, 0, ct])
    np.testing.assert_allclose(rot.opk_to_matrix([0, 0, t]) @ [1, 0, 0], [ct, st_, 0])
    # Order: R = R_X(ω) R_Y(φ) R_Z(κ).
    w, p, k = 0.3, -0.7, 1.1
    product = rot.opk_to_matrix([w, 0, 0]) @ rot.opk_to_matrix([0, p, 0])
    product = product @ rot.opk_to_matrix([0, 0, k])
    np.testing.assert_allclose(rot.opk_to_matrix([w, p, k]), product, atol=1e-15)


def test_opk_round_trip() -> None:
    rng = np.random.default_rng(6)
    n = 500
    angles = np.stack(
        [
            rng.uniform(-np.pi + 1e-9, np.pi, n),
            rng.uniform(-np.pi / 2 + 1e-3, np.pi / 2 - 1e-3, n),
            rng.uniform(-np.pi + 1e-9, np.pi, n),
        ],
        axis=-1,
    )
    back = rot.matrix_to_opk(rot.opk_to_matrix(angles))
    np.testing.assert_allclose(back, angles, atol=1e-12)


@pytest.mark.parametrize("phi", [np.pi / 2, -np.pi / 2, np.pi / 2 - 1e-9, -np.pi / 2 + 1e-12])
def test_opk_gimbal_lock_reproduces_matrix(phi: float) -> None:
    r = rot.opk_to_matrix([0.7, phi, -2.1])
    opk = rot.matrix_to_opk(r)
    assert abs(abs(opk[1]) - np.pi / 2) < 1e-8
    np.testing.assert_allclose(rot.opk_to_matrix(opk), r, atol=1e-15)


def test_opk_exact_gimbal_lock() -> None:
    r = np.array([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]])  # φ = 90°
    np.testing.assert_array_equal(rot.matrix_to_opk(r), [0.0, np.pi / 2, 0.0])


# --- round trips ------------------------------------------------------------------------------


def test_round_trips_random() -> None:
    r = random_rotations(2000)
    np.testing.assert_allclose(rot.quaternion_to_matrix(rot.matrix_to_quaternion(r)), r, atol=1e-15)
    np.testing.assert_allclose(rot.cayley_to_matrix(rot.matrix_to_cayley(r)), r, atol=2e-15)
    axis, angle = rot.matrix_to_axis_angle(r)
    np.testing.assert_allclose(rot.axis_angle_to_matrix(axis, angle), r, atol=1e-15)
    np.testing.assert_allclose(rot.opk_to_matrix(rot.matrix_to_opk(r)), r, atol=1e-15)
    q = random_quaternions(2000)
    assert same_rotation_quaternion(rot.matrix_to_quaternion(r), q).max() < 1e-15


def test_batch_shapes() -> None:
    r = random_rotations(24).reshape(2, 3, 4, 3, 3)
    assert rot.matrix_to_quaternion(r).shape == (2, 3, 4, 4)
    assert rot.matrix_to_cayley(r).shape == (2, 3, 4, 3)
    assert rot.matrix_to_opk(r).shape == (2, 3, 4, 3)
    axis, angle = rot.matrix_to_axis_angle(r)
    assert axis.shape == (2, 3, 4, 3) and angle.shape == (2, 3, 4)
    assert rot.axis_angle_to_matrix([0.0, 0.0, 1.0], np.linspace(0, 1, 5)).shape == (5, 3, 3)
    assert rot.cayley_to_matrix(np.zeros((0, 3))).shape == (0, 3, 3)
    assert rot.matrix_to_cayley(np.zeros((0, 3, 3))).shape == (0, 3)
    assert rot.matrix_to_quaternion(np.eye(3)).shape == (4,)


def mp_axis_angle_matrix(axis: np.ndarray, angle: mp.mpf) -> mp.matrix:
    """Rodrigues' matrix at 50 digits."""
    n = mp.matrix([mp.mpf(float(v)) for v in axis])
    n = n / mp.norm(n)
    k = mp.matrix([[0, -n[2], n[1]], [n[2], 0, -n[0]], [-n[1], n[0], 0]])
    return mp.eye(3) + mp.sin(angle) * k + (1 - mp.cos(angle)) * (k * k)


@pytest.mark.parametrize(
    "distance", [mp.mpf(0), mp.mpf("1e-12"), mp.mpf("1e-9"), mp.mpf("1e-8"), mp.mpf("1e-6")]
)
def test_axis_angle_near_half_turn_against_mpmath(distance: mp.mpf) -> None:
    mp.mp.dps = 50
    axis = np.array([0.36, -0.48, 0.8])
    angle = mp.pi - distance
    m = mp_axis_angle_matrix(axis, angle)
    r = np.array(m.tolist(), dtype=float)
    got_axis, got_angle = rot.matrix_to_axis_angle(r)
    assert abs(got_angle - float(angle)) < 4e-16 * 4
    # At 180° the axis is only defined up to sign.
    assert min(np.abs(got_axis - axis).max(), np.abs(got_axis + axis).max()) < 1e-15
    q = rot.matrix_to_quaternion(r)
    assert abs(q[0] - float(mp.cos(angle / 2))) < 1e-16 * 4
    np.testing.assert_allclose(rot.axis_angle_to_matrix(got_axis, got_angle), r, atol=1e-15)


@pytest.mark.parametrize("angle", ["1e-15", "1e-10", "1e-6", "1e-3"])
def test_axis_angle_tiny_angles_against_mpmath(angle: str) -> None:
    mp.mp.dps = 50
    axis = np.array([2.0, -1.0, 2.0]) / 3.0
    m = mp_axis_angle_matrix(axis, mp.mpf(angle))
    r = np.array(m.tolist(), dtype=float)
    got_axis, got_angle = rot.matrix_to_axis_angle(r)
    # Relative accuracy of the angle is kept even where arccos((tr R − 1)/2) would give 0.
    assert abs(got_angle / float(mp.mpf(angle)) - 1) < 1e-13
    np.testing.assert_allclose(got_axis, axis, atol=1e-6 if angle == "1e-15" else 1e-12)
    np.testing.assert_allclose(
        rot.matrix_to_cayley(r), np.tan(float(mp.mpf(angle)) / 2) * axis, rtol=1e-12, atol=1e-30
    )


def test_cayley_near_but_outside_margin_against_mpmath() -> None:
    mp.mp.dps = 50
    axis = np.array([0.0, 0.6, 0.8])
    angle = mp.pi - mp.mpf("1e-4")
    r = np.array(mp_axis_angle_matrix(axis, angle).tolist(), dtype=float)
    expected = np.array([float(mp.tan(angle / 2) * v) for v in axis])
    np.testing.assert_allclose(rot.matrix_to_cayley(r), expected, rtol=1e-11)


@pytest.mark.parametrize("distance", [0.0, 1e-12, 1e-8, 9e-7])
def test_cayley_refused_near_half_turn(distance: float) -> None:
    r = rot.axis_angle_to_matrix([1.0, 2.0, 2.0], np.pi - distance)
    with pytest.raises(ValueError, match=r"rotation holds a rotation by .* of 180°"):
        rot.matrix_to_cayley(r)
    q = rot.matrix_to_quaternion(r)
    with pytest.raises(ValueError, match="quaternion holds"):
        rot.quaternion_to_cayley(q)
    # Quaternion and axis-angle still represent it exactly.
    np.testing.assert_allclose(rot.quaternion_to_matrix(q), r, atol=1e-15)


def test_cayley_margin_is_adjustable() -> None:
    r = rot.axis_angle_to_matrix([0.0, 0.0, 1.0], np.pi - 1e-8)
    abc = rot.matrix_to_cayley(r, margin=1e-9)
    assert np.isfinite(abc).all() and abs(abc[2] - np.tan((np.pi - 1e-8) / 2)) < 1e-8 * abc[2]
    with pytest.raises(ValueError, match="margin"):
        rot.matrix_to_cayley(r, margin=-1.0)
    with pytest.raises(ValueError, match="margin"):
        rot.matrix_to_cayley(r, margin=4.0)


def test_huge_cayley_parameters_stay_finite() -> None:
    r = rot.cayley_to_matrix([[1e200, -2e200, 3e199], [1e8, 0.0, 0.0]])
    assert np.isfinite(r).all()
    np.testing.assert_allclose(
        np.swapaxes(r, -1, -2) @ r, np.broadcast_to(np.eye(3), r.shape), atol=1e-15
    )
    # a = 1e8 about X: cos θ = (1 − a²)/(1 + a²), sin θ = 2a/(1 + a²) = 2e-8.
    expected = np.array([[1.0, 0.0, 0.0], [0.0, -1.0, -2e-8], [0.0, 2e-8, -1.0]])
    np.testing.assert_allclose(r[1], expected, rtol=1e-15, atol=1e-15)


def test_canonical_quaternion_sign() -> None:
    q = rot.matrix_to_quaternion(random_rotations(200))
    assert np.all(q[:, 0] >= 0)
    half = rot.matrix_to_quaternion(np.diag([-1.0, -1.0, 1.0]))  # 180° about Z
    np.testing.assert_array_equal(half, [0.0, 0.0, 0.0, 1.0])


def test_identity() -> None:
    np.testing.assert_array_equal(rot.matrix_to_cayley(np.eye(3)), [0.0, 0.0, 0.0])
    axis, angle = rot.matrix_to_axis_angle(np.eye(3))
    np.testing.assert_array_equal(axis, [1.0, 0.0, 0.0])
    assert angle == 0.0


# --- hypothesis ---------------------------------------------------------------------------

finite = st.floats(-1e3, 1e3, allow_nan=False, allow_infinity=False)


@settings(max_examples=examples(200), deadline=None)
@given(arrays(np.float64, 3, elements=finite))
def test_cayley_round_trip_property(params: np.ndarray) -> None:
    r = rot.cayley_to_matrix(params)
    np.testing.assert_allclose(np.swapaxes(r, -1, -2) @ r, np.eye(3), atol=1e-14)
    assert np.linalg.det(r) > 0
    back = rot.matrix_to_cayley(r)  # |(a, b, c)| ≤ 1.8e3 is well inside the margin
    scale = 1.0 + np.linalg.norm(params) ** 2
    np.testing.assert_allclose(back, params, rtol=0, atol=1e-15 * scale)


@settings(max_examples=examples(200), deadline=None)
@given(arrays(np.float64, 4, elements=st.floats(-1.0, 1.0, allow_nan=False)))
def test_quaternion_round_trip_property(raw: np.ndarray) -> None:
    norm = np.linalg.norm(raw)
    assume(norm >= 1e-3)  # too short to normalise meaningfully
    q = raw / norm
    back = rot.matrix_to_quaternion(rot.quaternion_to_matrix(q))
    assert same_rotation_quaternion(back, q) < 1e-14


# --- validation -------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("function", "value", "message"),
    [
        (rot.matrix_to_cayley, np.eye(2), r"rotation must have shape \(\.\.\., 3, 3\)"),
        (rot.matrix_to_cayley, [[1, 0, 0], [0, 1]], "rotation cannot be read"),
        (rot.matrix_to_cayley, np.full((3, 3), np.nan), "rotation contains NaN"),
        (
            rot.matrix_to_cayley,
            np.where(np.eye(3) == 1, np.inf, 0.0),
            "rotation contains NaN or infinite",
        ),
        (rot.matrix_to_cayley, np.eye(3) * 1.01, "rotation is not orthonormal"),
        (rot.matrix_to_cayley, np.diag([1.0, 1.0, -1.0]), "rotation is a reflection"),
        (rot.matrix_to_cayley, np.eye(3) + 0j, "rotation must hold real numbers"),
        (rot.matrix_to_cayley, "eye", "rotation must hold real numbers"),
        (rot.matrix_to_quaternion, np.zeros((3, 3)), "rotation is not orthonormal"),
        (rot.matrix_to_axis_angle, np.eye(4), "rotation must have shape"),
        (rot.matrix_to_opk, -np.eye(3), "rotation is a reflection"),
        (rot.cayley_to_matrix, [1.0, 2.0], r"cayley must have shape \(\.\.\., 3\)"),
        (rot.cayley_to_matrix, [1.0, np.nan, 0.0], "cayley contains NaN"),
        (rot.cayley_to_quaternion, [np.inf, 0.0, 0.0], "cayley contains NaN or infinite"),
        (rot.quaternion_to_matrix, [1.0, 1.0, 0.0, 0.0], "quaternion must be a unit quaternion"),
        (rot.quaternion_to_matrix, [1.0, 0.0, 0.0], "quaternion must have shape"),
        (rot.quaternion_to_cayley, [0.0, 0.0, 0.0, 0.0], "quaternion must be a unit"),
        (rot.opk_to_matrix, [0.1, 0.2], "angles must have shape"),
        (rot.skew, [[1.0, 2.0]], "vector must have shape"),
    ],
)
def test_bad_input_raises(function, value, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        function(value)


def test_bad_axis_angle_and_tolerance() -> None:
    with pytest.raises(ValueError, match="axis must be non-zero"):
        rot.axis_angle_to_matrix([0.0, 0.0, 0.0], 1.0)
    with pytest.raises(ValueError, match="angle contains NaN"):
        rot.axis_angle_to_matrix([0.0, 0.0, 1.0], np.nan)
    with pytest.raises(ValueError, match="axis must have shape"):
        rot.axis_angle_to_matrix([0.0, 1.0], 1.0)
    with pytest.raises(ValueError, match="tol must be a finite number"):
        rot.matrix_to_quaternion(np.eye(3), tol=-1.0)
    with pytest.raises(ValueError, match="tol must be a finite number"):
        rot.quaternion_to_matrix([1.0, 0.0, 0.0, 0.0], tol=float("nan"))


def test_tolerance_accepts_slightly_perturbed_input() -> None:
    r = random_rotations(1)[0] + 1e-11
    q = rot.matrix_to_quaternion(r)
    assert abs(np.linalg.norm(q) - 1) < 1e-15
    with pytest.raises(ValueError, match="not orthonormal"):
        rot.matrix_to_quaternion(r, tol=1e-12)
    assert np.allclose(rot.quaternion_to_matrix([1.0 + 1e-10, 0, 0, 0]), np.eye(3), atol=1e-15)


def test_extreme_magnitudes_are_refused_or_handled_without_warnings() -> None:
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no overflow RuntimeWarning either
        with pytest.raises(ValueError, match="rotation is not orthonormal"):
            rot.matrix_to_quaternion(np.eye(3) * 1e200)
        with pytest.raises(ValueError, match="quaternion must be a unit"):
            rot.quaternion_to_matrix([1e200, 0.0, 0.0, 0.0])
        # The axis is normalised without overflow or underflow.
        for scale in (1e300, 1e-300):
            r = rot.axis_angle_to_matrix(np.array([0.0, 0.0, 1.0]) * scale, np.pi / 2)
            np.testing.assert_allclose(r, [[0, -1, 0], [1, 0, 0], [0, 0, 1]], atol=1e-15)
    with pytest.raises(ValueError, match="tol must be a finite number"):
        rot.matrix_to_cayley(np.eye(3), tol=True)


def test_rotation_vector_to_matrix_is_opencv_rodrigues() -> None:
    import cv2

    rv = np.random.default_rng(7).normal(size=(50, 3)) * 2.0
    mats = rot.rotation_vector_to_matrix(rv)
    for v, m in zip(rv, mats, strict=True):
        assert np.abs(m - cv2.Rodrigues(v)[0]).max() < 1e-14
    assert np.array_equal(rot.rotation_vector_to_matrix(np.zeros(3)), np.eye(3))
    with pytest.raises(ValueError, match="vector"):
        rot.rotation_vector_to_matrix([1.0, 2.0])
