"""The classical method: derivation in ω-φ-κ, generated kernel, iteration, statistics.

Independent references: sympy's own ``rot_axis1..3`` (passive rotations, so transposed), the
numpy ω-φ-κ of :mod:`resection.rotations`, a hand-written numpy projection (eq. 1 multiplied
by Rᵀ, no sympy), central finite differences for the design matrix, mpmath at 50 digits (the
projection and its derivatives at the UTM-sized eight-point example) and a Monte Carlo run for
the covariance.
"""

from __future__ import annotations

import importlib.util
from pathlib import Path

import mpmath
import numpy as np
import pytest
import sympy as sp

from derivations import classical as cl
from derivations import symbols as sym
from derivations.codegen import classical as codegen_classical
from derivations.collinearity import luhmann_form
from derivations.exact import is_zero
from resection import cli, resect_classical, rotations, studies
from resection.classical import collinearity, statistics

Z = 150.0
EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def _projection(objects: np.ndarray, centre: np.ndarray, opk: np.ndarray, z: float):
    """Plain numpy: u = Rᵀ (X − X0) = λ (x, y, −z)."""
    u = (objects - centre) @ rotations.opk_to_matrix(opk)
    lam = -u[:, 2] / z
    return u[:, :2] / lam[:, None], lam


def _scene(seed: int, n: int = 8, opk=(0.05, -0.03, 0.4)):
    rng = np.random.default_rng(seed)
    opk = np.asarray(opk, dtype=float)
    rot = rotations.opk_to_matrix(opk)
    centre = rng.uniform(-500, 500, 3) + np.array([0.0, 0.0, 1500.0])
    xy = rng.uniform(-90, 90, (n, 2))
    lam = rng.uniform(8.0, 11.0, n)
    objects = centre + lam[:, None] * (np.c_[xy, np.full(n, -Z)] @ rot.T)
    return xy, objects, centre, opk


# ------------------------------------------------------------------------------ derivation


def test_elementary_rotations_match_sympy_rot_axis() -> None:
    t = sp.Symbol("t", real=True)
    for axis, passive in enumerate((sp.rot_axis1, sp.rot_axis2, sp.rot_axis3)):
        diff = (cl.elementary_rotation(t, axis) - passive(t).T).applyfunc(sp.simplify)
        assert diff == sp.zeros(3, 3)


@pytest.mark.slow
def test_opk_rotation_orthogonal_and_matches_runtime_convention() -> None:
    assert cl.orthogonality() == sp.zeros(3, 3)
    rng = np.random.default_rng(0)
    for angles in rng.uniform(-3, 3, (5, 3)):
        subs = dict(zip(cl.ANGLES, angles, strict=True))
        r = np.array(cl.opk_rotation().subs(subs).evalf(), dtype=float)
        assert np.abs(r - rotations.opk_to_matrix(angles)).max() < 1e-14


@pytest.mark.slow
def test_collinearity_equations_solve_eq_1() -> None:
    assert cl.collinearity_check() == sp.zeros(3, 1)


def test_collinearity_equations_are_luhmanns_form_with_the_opk_rotation() -> None:
    # the same elimination of λ as derivations.collinearity (written there for point i)
    generic = {sym.X[1]: cl.Xp, sym.Y[1]: cl.Yp, sym.Z[1]: cl.Zp}
    luhmann = luhmann_form(1, cl.opk_rotation())
    for ours, theirs in zip(cl.collinearity_equations(), luhmann, strict=True):
        assert is_zero(cl.to_trig_symbols(ours - theirs.xreplace(generic)))


def test_design_matrix_is_the_jacobian_of_the_collinearity_equations() -> None:
    j = cl.design_matrix()
    assert j.shape == (2, 6)
    xe, _ = cl.collinearity_equations()
    # spot check: ∂x/∂κ = y·(−1)… is not typed anywhere; compare with sympy.diff directly
    assert sp.simplify(j[0, 5] - sp.diff(xe, cl.kappa)) == 0


def test_reduction_to_x_minus_x0_is_proved_not_typed() -> None:
    invariance, chain = cl.reduction_check()
    assert invariance.shape == (15, 3) and chain.shape == (2, 3)
    assert is_zero(invariance) and is_zero(chain)
    # not 0 = 0: the centre columns and the Jacobian in ΔX are non-zero and cancel
    xy = sp.Matrix([cl.reduced(e) for e in cl.collinearity_equations()])
    assert not is_zero(cl.to_trig_symbols(xy.jacobian(cl.REDUCED)))
    # X0 is gone from every kernel output, and nothing but ΔX, z and the angles remains
    allowed = {*cl.REDUCED, sym.z, *cl.ANGLES}
    for e in (*xy, *cl.design_matrix().applyfunc(cl.reduced)):
        assert e.free_symbols <= allowed
    # the kernel's inputs are the reduced coordinates, not the point and the centre
    assert codegen_classical.kernel().input_names[:4] == ["dX", "dY", "dZ", "z"]


def test_generated_kernel_is_up_to_date() -> None:
    for path, text in codegen_classical.outputs().items():
        assert path.read_text(encoding="utf-8") == text, f"{path} is stale: regenerate"


# ---------------------------------------------------------------------------- the kernel


@pytest.mark.parametrize("seed", range(4))
def test_kernel_projection_matches_plain_numpy(seed: int) -> None:
    _, objects, centre, _ = _scene(seed)
    opk = np.random.default_rng(seed).uniform(-0.5, 0.5, 3)
    xy, lam, _ = collinearity(objects, centre, opk, Z)
    ref_xy, ref_lam = _projection(objects, centre, opk, Z)
    assert np.abs(xy - ref_xy).max() < 1e-12 * np.abs(ref_xy).max()
    assert np.abs(lam - ref_lam).max() < 1e-12 * np.abs(ref_lam).max()


@pytest.mark.parametrize("seed", range(4))
def test_kernel_design_matrix_matches_finite_differences(seed: int) -> None:
    _, objects, centre, _ = _scene(seed)
    opk = np.random.default_rng(seed + 10).uniform(-1.0, 1.0, 3)
    _, _, jac = collinearity(objects, centre, opk, Z)
    p0 = np.concatenate([centre, opk])
    for k, h in enumerate((1e-3, 1e-3, 1e-3, 1e-7, 1e-7, 1e-7)):
        dp = np.zeros(6)
        dp[k] = h
        hi, _ = _projection(objects, (p0 + dp)[:3], (p0 + dp)[3:], Z)
        lo, _ = _projection(objects, (p0 - dp)[:3], (p0 - dp)[3:], Z)
        fd = (hi - lo) / (2 * h)
        assert np.abs(jac[:, :, k] - fd).max() <= 1e-6 * np.abs(fd).max() + 1e-12


def _eight_point_example():
    """(objects (8, 3) m, centre, ω-φ-κ rad, z mm) of examples/eight_points.txt at its true pose
    (UTM-sized: X ≈ 5e5 m, Y ≈ 5.4e6 m), as examples/make_examples.py states it."""
    spec = importlib.util.spec_from_file_location("make_examples", EXAMPLES / "make_examples.py")
    truth = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(truth)
    points = cli.parse((EXAMPLES / "eight_points.txt").read_text(encoding="utf-8"), "eight")
    opk = np.radians(truth.OPK_DEGREES)
    return points.objects, truth.CENTRE, opk, points.camera_constant


def _mpmath_projection(objects, centre, cos, sin, z):
    """Eq. 1 solved for (x, y) and λ at 50 digits: u = Rᵀ (X − X0) = λ (x, y, −z), with
    R = R_X(ω) R_Y(φ) R_Z(κ) built from the given sines and cosines (floats or mpf, taken
    exactly: the test passes the very float64 values the kernel gets)."""
    with mpmath.workdps(50):
        c, s = [mpmath.mpf(v) for v in cos], [mpmath.mpf(v) for v in sin]
        rx = mpmath.matrix([[1, 0, 0], [0, c[0], -s[0]], [0, s[0], c[0]]])
        ry = mpmath.matrix([[c[1], 0, s[1]], [0, 1, 0], [-s[1], 0, c[1]]])
        rz = mpmath.matrix([[c[2], -s[2], 0], [s[2], c[2], 0], [0, 0, 1]])
        rt = (rx * ry * rz).T
        xy, lam = [], []
        for point in objects:
            d = mpmath.matrix(
                [mpmath.mpf(p) - mpmath.mpf(q) for p, q in zip(point, centre, strict=True)]
            )
            u = rt * d
            lam.append(-u[2] / z)
            xy.append([u[0] / lam[-1], u[1] / lam[-1]])
        return xy, lam


def test_kernel_projection_at_utm_coordinates_matches_mpmath() -> None:
    # The kernel takes the reduced coordinates X − X0: an expanded X·s − X0·s would cancel at
    # UTM-sized coordinates (measured 1.3e-12 mm = 8e-15 z here before the kernel was reduced).
    objects, centre, opk, z = _eight_point_example()
    xy, lam, _ = collinearity(objects, centre, opk, z)
    ref_xy, ref_lam = _mpmath_projection(objects, centre, np.cos(opk), np.sin(opk), z)
    err_xy = max(abs(mpmath.mpf(float(xy[i, k])) - ref_xy[i][k]) for i in range(8) for k in (0, 1))
    err_lam = max(abs(mpmath.mpf(float(lam[i])) / ref_lam[i] - 1) for i in range(8))
    assert err_xy < 1e-15 * z, float(err_xy)
    assert err_lam < 1e-15, float(err_lam)


def _design_matrix_error(jac, objects, centre, opk, z) -> float:
    """Largest |J − J_ref| / max |J_ref| over each column, J_ref the 50-digit numerical
    derivative (``mpmath.diff``) of eq. 1's projection in (X0, Y0, Z0, ω, φ, κ)."""

    def coordinate(p, point, k):
        cos, sin = [mpmath.cos(a) for a in p[3:]], [mpmath.sin(a) for a in p[3:]]
        return _mpmath_projection([point], p[:3], cos, sin, z)[0][0][k]

    def derivative(p0, col, point, k):
        def along(t):
            return coordinate([t if m == col else v for m, v in enumerate(p0)], point, k)

        # central difference, step 1e-12: truncation ~1e-24, rounding ~1e-38 at 50 digits
        return mpmath.diff(along, p0[col], h=mpmath.mpf("1e-12"))

    worst = 0.0
    with mpmath.workdps(50):
        p0 = [mpmath.mpf(v) for v in (*centre, *opk)]
        for col in range(6):
            ref = [[derivative(p0, col, point, k) for k in (0, 1)] for point in objects]
            scale = max(abs(v) for row in ref for v in row)
            for i, row in enumerate(ref):
                for k in (0, 1):
                    err = abs(mpmath.mpf(jac[i, k, col]) - row[k]) / scale
                    worst = max(worst, float(err))
    return worst


def test_kernel_design_matrix_at_utm_coordinates_matches_mpmath() -> None:
    # measured with the unreduced kernel (X, X0 as inputs): 1.6e-13 at this example
    objects, centre, opk, z = _eight_point_example()
    _, _, jac = collinearity(objects, centre, opk, z)
    assert _design_matrix_error(jac, objects, centre, opk, z) < 1e-14


# ---------------------------------------------------------------------- the iteration


@pytest.mark.parametrize("seed", range(4))
def test_classical_converges_to_the_truth_from_approximate_values(seed: int) -> None:
    xy, objects, centre, opk = _scene(seed)
    start_c = centre + np.array([50.0, -40.0, 100.0])
    res = resect_classical(xy, objects, Z, start_c, opk + np.array([0.1, -0.1, 0.3]))
    assert res.converged
    assert 2 <= res.iterations <= 15
    assert np.linalg.norm(res.centre - centre) < 1e-8 * 1500
    assert np.abs(res.rotation - rotations.opk_to_matrix(opk)).max() < 1e-11
    assert np.abs(res.residuals).max() < 1e-9
    assert all(v > 0 for v in res.scales)


def test_classical_flags_divergence_honestly() -> None:
    xy, objects, centre, opk = _scene(3, n=6)
    bad = [
        resect_classical(xy, objects, Z, centre, opk + np.array([0.0, 0.0, 2.5])),  # κ 143° off
        resect_classical(xy, objects, Z, centre, opk + np.array([0.0, 1.4, 0.0])),  # φ 80° off
        resect_classical(xy, objects, Z, centre * [1, 1, -1], opk),  # below the ground
    ]
    for res in bad:
        assert not res.converged
        assert np.all(np.isfinite(res.rotation)) and np.all(np.isfinite(res.centre))
    # a result claiming convergence is never far from the truth in these runs
    for d in np.linspace(-3.0, 3.0, 13):
        for axis in range(3):
            res = resect_classical(xy, objects, Z, centre, opk + d * np.eye(3)[axis])
            if res.converged:
                assert np.linalg.norm(res.centre - centre) < 1e-6


def test_statistics_sigma0_and_covariance() -> None:
    xy, objects, centre, opk = _scene(5, n=10)
    rng = np.random.default_rng(7)
    sigma = 0.005
    noisy = xy + rng.normal(0, sigma, xy.shape)
    res = resect_classical(noisy, objects, Z, centre, opk)
    assert res.converged
    # σ0² = vᵀv / (2n − 6), recomputed from the residuals by hand
    v = res.residuals
    assert res.sigma0 == pytest.approx(np.sqrt(np.sum(v**2) / (2 * 10 - 6)), rel=1e-12)
    # the residuals are observed − computed by the independent projection
    ref, _ = _projection(objects, res.centre, res.opk, Z)
    assert np.abs(v - (noisy - ref)).max() < 1e-10
    # covariance = σ0² (AᵀA)⁻¹ with A by finite differences at the solution
    p0 = res.parameters
    a = np.zeros((20, 6))
    for k, h in enumerate((1e-3, 1e-3, 1e-3, 1e-7, 1e-7, 1e-7)):
        dp = np.zeros(6)
        dp[k] = h
        hi, _ = _projection(objects, (p0 + dp)[:3], (p0 + dp)[3:], Z)
        lo, _ = _projection(objects, (p0 - dp)[:3], (p0 - dp)[3:], Z)
        a[:, k] = ((hi - lo) / (2 * h)).reshape(-1)
    cov = res.sigma0**2 * np.linalg.inv(a.T @ a)
    assert np.allclose(res.covariance, cov, rtol=1e-4, atol=0)


def test_covariance_predicts_the_monte_carlo_scatter() -> None:
    xy, objects, centre, opk = _scene(6, n=10)
    rng = np.random.default_rng(11)
    sigma = 0.005
    runs = [resect_classical(xy + rng.normal(0, sigma, xy.shape), objects, Z, centre, opk)
            for _ in range(200)]  # fmt: skip
    assert all(r.converged for r in runs)
    est = np.array([r.parameters for r in runs])
    # the a-priori covariance (σ known): σ² (AᵀA)⁻¹ = covariance · σ²/σ0² of any run
    ref = runs[0].covariance * sigma**2 / runs[0].sigma0 ** 2
    ratio = est.std(axis=0) / np.sqrt(np.diag(ref))
    assert np.all((ratio > 0.8) & (ratio < 1.2)), ratio
    assert np.mean([r.sigma0 for r in runs]) == pytest.approx(sigma, rel=0.1)


def test_three_points_have_no_statistics() -> None:
    xy, objects, centre, opk = _scene(2, n=3)
    res = resect_classical(xy, objects, Z, centre + 10.0, opk + 0.05)
    assert res.converged
    assert res.sigma0 is None and res.covariance is None and res.standard_deviations is None


# -------------------------------------------------------------------------- bad input


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"image_points": np.zeros((4, 3))}, "image_points"),
        ({"object_points": np.zeros((5, 3))}, "object_points"),
        ({"image_points": np.full((4, 2), np.nan)}, "image_points"),
        ({"camera_constant": -1.0}, "camera_constant"),
        ({"camera_constant": 0.0}, "camera_constant"),
        ({"initial_centre": [1.0, 2.0]}, "initial_centre"),
        ({"initial_opk": [0.0, np.inf, 0.0]}, "initial_opk"),
        ({"principal_point": [0.0]}, "principal_point"),
        ({"max_iterations": 0}, "max_iterations"),
        ({"image_points": np.zeros((2, 2)), "object_points": np.eye(3)[:2]}, "image_points"),
        ({"object_points": [[0, 0, 0], [1, 1, 1], [2, 2, 2], [3, 3, 3.0]]}, "object_points"),
    ],
)
def test_bad_input_raises_naming_the_argument(kwargs: dict, name: str) -> None:
    xy, objects, centre, opk = _scene(0, n=4)
    args = {
        "image_points": xy,
        "object_points": objects,
        "camera_constant": Z,
        "initial_centre": centre,
        "initial_opk": opk,
    }
    args.update(kwargs)
    with pytest.raises(ValueError, match=name):
        resect_classical(**args)


def test_statistics_helper_at_the_true_pose_has_zero_residuals() -> None:
    xy, objects, centre, opk = _scene(1)
    residuals, lam, sigma0, cov = statistics(xy, objects, centre, rotations.opk_to_matrix(opk), Z)
    assert np.abs(residuals).max() < 1e-10
    assert np.all(lam > 0) and sigma0 < 1e-10 and cov.shape == (6, 6)


def test_batched_classical_study_matches_the_runtime_method() -> None:
    # resection.studies.classical_batch (notebook 07's throughput study) must be the same
    # iteration as resect_classical, photograph by photograph
    rng = np.random.default_rng(9)
    scenes = [studies.aerial_scene(rng) for _ in range(20)]
    z = studies.AERIAL["z"]
    noise = rng.normal(0, 0.005, (20, studies.AERIAL["n"], 2))
    image = np.array([s[0] for s in scenes]) + noise
    objects = np.array([s[1] for s in scenes])
    approx = [studies.textbook_approximations(i, o, z) for i, o in zip(image, objects, strict=True)]
    c0 = np.array([a[0] for a in approx])
    a0 = np.array([a[1] for a in approx])
    centre, opk, conv, its = studies.classical_batch(image, objects, z, c0, a0)
    for k in range(20):
        ref = resect_classical(image[k], objects[k], z, c0[k], a0[k])
        assert ref.converged == conv[k] and ref.iterations == its[k]
        assert np.linalg.norm(ref.centre - centre[k]) < 1e-8
        assert np.abs(rotations.opk_to_matrix(opk[k]) - ref.rotation).max() < 1e-11


def test_axis_flip_derived_equals_the_runtime_constant() -> None:
    from resection.pose import AXIS_FLIP

    flip = cl.axis_flip()
    assert flip.det() == 1
    assert np.array_equal(np.array(flip, dtype=float), AXIS_FLIP)
