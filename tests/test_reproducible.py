"""resection.reproducible: accuracy against mpmath and the runtime's conventions, and the same
operations as plain Python floats (IEEE 754, correctly rounded on every machine) in the same
order.

The bits on another CPU path are checked by the CI step that re-runs the notebooks with another
BLAS kernel, SIMD level and libm (.ci/run); here, what can be checked on one machine.
"""

from __future__ import annotations

import math

import mpmath
import numpy as np
import pytest

from resection import reproducible, rotations, studies


def _ulps(value: float, exact: mpmath.mpf) -> float:
    """|value − exact| in units of the last place of the double nearest ``exact``."""
    ref = float(exact)
    return float(abs(mpmath.mpf(value) - exact) / np.spacing(abs(ref))) if ref else abs(value)


@pytest.fixture(scope="module")
def angles() -> np.ndarray:
    rng = np.random.default_rng(7)
    multiples = np.arange(-400, 401) * (math.pi / 4)  # the reduction's edges and the zeros
    return np.r_[rng.uniform(-7, 7, 3000), rng.uniform(-8e5, 8e5, 300), multiples, 0.0, 1e-300]


def test_sine_and_cosine_within_two_ulps_of_mpmath(angles: np.ndarray) -> None:
    sin, cos = reproducible.sincos(angles)
    with mpmath.workprec(160):
        worst_sin = max(
            _ulps(s, mpmath.sin(mpmath.mpf(x))) for s, x in zip(sin, angles, strict=True)
        )
        worst_cos = max(
            _ulps(c, mpmath.cos(mpmath.mpf(x))) for c, x in zip(cos, angles, strict=True)
        )
    assert worst_sin <= 2 and worst_cos <= 2, (worst_sin, worst_cos)


def test_angles_out_of_range_give_nan_not_a_wrong_value() -> None:
    bad = np.array([np.inf, -np.inf, np.nan, 1e6, -1e300])
    sin, cos = reproducible.sincos(np.r_[bad, 1.0])
    assert np.all(np.isnan(sin[:-1])) and np.all(np.isnan(cos[:-1]))
    assert sin[-1] == pytest.approx(math.sin(1.0), rel=1e-15)


def test_arctan2_within_two_ulps_of_mpmath_in_every_octant() -> None:
    rng = np.random.default_rng(8)
    y = rng.normal(size=4000) * 10.0 ** rng.integers(-8, 8, 4000)
    x = rng.normal(size=4000) * 10.0 ** rng.integers(-8, 8, 4000)
    got = reproducible.arctan2(y, x)
    with mpmath.workprec(160):
        exact = (mpmath.atan2(mpmath.mpf(v), mpmath.mpf(u)) for v, u in zip(y, x, strict=True))
        worst = max(_ulps(a, e) for a, e in zip(got, exact, strict=True))
    assert worst <= 2, worst


@pytest.mark.parametrize(
    ("y", "x", "expected"),
    [(0.0, 1.0, 0.0), (0.0, -1.0, math.pi), (-0.0, -1.0, -math.pi), (1.0, 0.0, math.pi / 2),
     (-1.0, 0.0, -math.pi / 2), (0.0, 0.0, 0.0), (1.0, 1.0, math.pi / 4),
     (-1.0, -1.0, -3 * math.pi / 4), (1e-300, 1e300, 0.0), (5.0, -5.0, 3 * math.pi / 4)],
)  # fmt: skip
def test_arctan2_on_the_axes_and_diagonals(y: float, x: float, expected: float) -> None:
    assert float(reproducible.arctan2(y, x)) == pytest.approx(expected, rel=1e-15, abs=1e-300)


def test_matmul_and_norm_are_the_ordered_sums_of_python_floats() -> None:
    rng = np.random.default_rng(9)
    a, b = rng.normal(size=(20, 3, 4)), rng.normal(size=(20, 4, 2))
    got = reproducible.matmul(a, b)
    for p in range(20):
        for i in range(3):
            for j in range(2):
                total = float(a[p, i, 0]) * float(b[p, 0, j])
                for k in range(1, 4):
                    total = total + float(a[p, i, k]) * float(b[p, k, j])
                assert got[p, i, j] == total  # bit for bit
    v = rng.normal(size=(50, 5))
    expected = [math.sqrt(sum((float(e) * float(e) for e in row), 0.0)) for row in v]
    # sum() starts from 0.0, and 0.0 + x is x: the same order as the module's
    assert np.array_equal(reproducible.norm(v), expected)
    assert np.allclose(got, a @ b, rtol=1e-14, atol=1e-14)


def test_rotations_match_the_runtime_conventions() -> None:
    rng = np.random.default_rng(10)
    opk = rng.uniform(-3, 3, (200, 3)) * np.array([1.0, 0.5, 1.0])
    r = reproducible.opk_to_matrix(*opk.T)
    assert np.abs(r - rotations.opk_to_matrix(opk)).max() < 1e-15
    assert np.abs(reproducible.matrix_to_opk(r) - opk).max() < 1e-14
    axis, angle = rng.normal(size=(200, 3)), rng.uniform(-4, 4, 200)
    got = reproducible.axis_angle_to_matrix(axis, angle)
    assert np.abs(got - rotations.axis_angle_to_matrix(axis, angle)).max() < 4e-15
    directions = reproducible.random_directions(rng, 2000)
    assert np.abs(reproducible.norm(directions) - 1).max() < 1e-15
    assert np.abs(directions.mean(axis=0)).max() < 0.05  # uniform: no preferred side


def test_least_squares_agrees_with_mpmath_and_gives_nan_for_a_failed_step() -> None:
    rng = np.random.default_rng(11)
    design = rng.normal(size=(12, 16, 6)) * np.array([1e-3, 1e-3, 1e-3, 10.0, 10.0, 10.0])
    rhs = rng.normal(size=(12, 16))
    got = reproducible.solve_least_squares(design, rhs)
    for p in range(12):
        with mpmath.workprec(200):
            a, b = mpmath.matrix(design[p].tolist()), mpmath.matrix(rhs[p].tolist())
            ref = np.array([float(v) for v in mpmath.lu_solve(a.T * a, a.T * b)])
        # normal equations: relative error ≲ κ² ε (1 + ‖b‖ / (‖A‖ ‖x‖)), κ the condition
        # number of the equilibrated columns A, x the solution in their units
        scale = np.linalg.norm(design[p], axis=0)
        columns, x = design[p] / scale, ref * scale
        kappa = np.linalg.cond(columns)
        ratio = np.linalg.norm(rhs[p]) / (np.linalg.norm(columns, 2) * np.linalg.norm(x))
        bound = 10 * kappa**2 * np.finfo(float).eps * (1 + ratio)
        assert np.linalg.norm((got[p] - ref) * scale) <= bound * np.linalg.norm(x)
    broken = design.copy()
    broken[0, :, 5] = 0.0  # an unknown that no equation sees
    broken[1, 3, 2] = np.nan  # a design matrix that is not finite
    broken[2, 4, 0] = np.inf
    step = reproducible.solve_least_squares(broken, rhs)
    assert np.all(np.isnan(step[:3])) and np.all(np.isfinite(step[3:]))


def test_basin_study_repeats_itself_and_separates_near_from_far_starts() -> None:
    # every start within 10° converges (far from the basin's edge); from 150° many do not
    first = studies.convergence_basin([10.0, 150.0], trials=12, seed=3)
    again = studies.convergence_basin([10.0, 150.0], trials=12, seed=3)
    assert all(np.array_equal(first[k], again[k], equal_nan=True) for k in first)
    assert first["converged"][0] == 1.0 and first["wrong"][0] == 0.0
    assert first["converged"][1] < 1.0  # from 150° the classical method often fails
