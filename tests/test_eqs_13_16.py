"""Eqs. 13–16: derived forms, verdicts, counterexamples, exact end-to-end recovery, rank.

Independent references used here: plain ``fractions.Fraction`` arithmetic on the object points
of :func:`rational_configuration` (eq. 1 forward), numpy's ``cond``, and hand-derived lists of
the misprinted entries (printed z-terms vs eq. 1's image vector (x, y, −z)).
"""

from __future__ import annotations

from fractions import Fraction

import cv2
import numpy as np
import poselib
import pytest
import sympy as sp
from helpers import clear_caches

from derivations import collinearity, printed
from derivations import projection_centre as pc
from derivations import rotation_parameters as rp
from derivations import scale_factors as sf
from derivations import symbols as s
from derivations.cayley import rotation_matrix
from derivations.configurations import Configuration, rational_configuration

SEEDS = tuple(range(8))


def _fr(q: sp.Rational) -> Fraction:
    return Fraction(int(q.p), int(q.q))


def _pair_vectors_fraction(config: Configuration) -> list[tuple[list, list]]:
    """(d_ij, u_ij) in Fractions straight from the configuration (no sympy derivation)."""
    z = _fr(config.camera_constant)
    pts = [[_fr(v) for v in p] for p in config.objects]
    rays = [[_fr(lam) * _fr(x), _fr(lam) * _fr(y), -_fr(lam) * z]
            for lam, (x, y) in zip(config.scales, config.image, strict=True)]  # fmt: skip
    out = []
    for i, j in s.PAIRS:
        d = [pts[i - 1][k] - pts[j - 1][k] for k in range(3)]
        u = [rays[i - 1][k] - rays[j - 1][k] for k in range(3)]
        out.append((d, u))
    return out


# --- derivation identities ----------------------------------------------------------------


def test_structure_identities_are_proved() -> None:
    ids = rp.structure_identities()
    assert set(ids) == {"rows", "normal_matrix", "normal_vector", "cycle", "skew_is_cross",
                        "i_plus_r"}  # fmt: skip
    assert all(ids.values()), ids


def test_observation_equations_reproduce_eq6() -> None:
    lhs, A = rp.observation_equations()
    assert lhs.shape == (9, 1) and A.shape == (9, 3)
    from derivations.collinearity import difference_equations

    diffs = difference_equations()
    f = sp.Matrix([e for p in s.PAIRS for e in diffs[p]])
    assert (A * sp.Matrix(s.CAYLEY) - lhs - f).applyfunc(sp.expand) == sp.zeros(9, 1)
    # the paper's row order and sign: first row of l is X12 − λ1x1 + λ2x2
    assert sp.expand(lhs[0] - (s.Xd[(1, 2)] - s.lam[1] * s.x[1] + s.lam[2] * s.x[2])) == 0


@pytest.mark.slow
def test_nine_equations_consistent_on_model() -> None:
    assert rp.consistent_on_model()


@pytest.mark.parametrize("seed", SEEDS)
def test_normal_equations_against_fraction_arithmetic(seed: int) -> None:
    config = rational_configuration(seed)
    data = rp.data_substitution(config)
    N = rp.normal_matrix().xreplace(data)
    n = rp.normal_vector().xreplace(data)
    N_ref = [[Fraction(0)] * 3 for _ in range(3)]
    n_ref = [Fraction(0)] * 3
    for d, u in _pair_vectors_fraction(config):
        w = [d[k] + u[k] for k in range(3)]
        ww = sum(v * v for v in w)
        for r in range(3):
            for q in range(3):
                N_ref[r][q] += (ww if r == q else 0) - w[r] * w[q]
        cross = [u[1] * d[2] - u[2] * d[1], u[2] * d[0] - u[0] * d[2], u[0] * d[1] - u[1] * d[0]]
        for r in range(3):
            n_ref[r] += 2 * cross[r]
    assert [[_fr(N[r, q]) for q in range(3)] for r in range(3)] == N_ref
    assert [_fr(v) for v in n] == n_ref
    # the true (a, b, c) solves the derived normal equations exactly
    assert N * sp.Matrix(config.cayley) == n


# --- printed vs derived ---------------------------------------------------------------------


def test_printed_mismatches_are_the_z_terms() -> None:
    cmp = rp.comparison()
    # by hand: the Z-rows of l and the b- (rows x) and a- (rows y) coefficients carry (λi−λj)z
    assert cmp["13_lhs"] == ["f36", "f69", "f93"]
    assert cmp["13_matrix"] == ["f14:b", "f25:a", "f47:b", "f58:a", "f71:b", "f82:a"]
    assert [k for k in rp.ENTRIES if k in cmp["14"]] == ["a11", "a13", "a22", "a23"]
    assert cmp["15"] == ["n1", "n2"]
    for key in ("13_is_mirror", "14_is_printed_AtA", "15_is_printed_Atl", "14_is_mirror",
                "15_is_mirror", "14_symmetric"):  # fmt: skip
        assert cmp[key] is True, key


def test_printed_13_is_image_vector_plus_z() -> None:
    # independent of comparison(): rebuild the derived rows with v = (x, y, +z) by hand
    lhs, A = printed.equation("13")
    for k, (i, j) in enumerate(s.PAIRS):
        d = sp.Matrix([s.Xd[(i, j)], s.Yd[(i, j)], s.Zd[(i, j)]])
        u = s.lam[i] * sp.Matrix([s.x[i], s.y[i], s.z]) - s.lam[j] * sp.Matrix(
            [s.x[j], s.y[j], s.z]
        )
        w = d + u
        assert (lhs[3 * k : 3 * k + 3, 0] - (d - u)).applyfunc(sp.expand) == sp.zeros(3, 1)
        assert (A[3 * k : 3 * k + 3, :] + s.skew(*w)).applyfunc(sp.expand) == sp.zeros(3, 3)


@pytest.mark.parametrize("equation", ["13", "14", "15"])
def test_erratum_counterexample(equation: str) -> None:
    (v,) = [v for v in rp.verdicts() if v.equation == equation]
    assert v.verdict == "erratum" and v.corrected
    cx = v.counterexample
    assert cx["seed"] == rp.COUNTEREXAMPLE_SEED
    assert any(r != 0 for r in cx["printed_residual"])
    assert all(r == 0 for r in cx["corrected_residual"])


def test_erratum_13_on_fractions() -> None:
    # printed Z-row vs the true l3 = Z12 − u_z computed without sympy derivations
    config = rational_configuration(rp.COUNTEREXAMPLE_SEED)
    data = rp.data_substitution(config)
    (d, u), *_ = _pair_vectors_fraction(config)
    lhs_p, _ = printed.equation("13")
    lhs_d, _ = rp.observation_equations()
    assert _fr(lhs_d[2].xreplace(data)) == d[2] - u[2]
    assert _fr(lhs_p[2].xreplace(data)) != d[2] - u[2]


def test_corrected_summation_forms_sum_to_derived() -> None:
    entries, _n_half, ok = rp.corrected_summation_forms()
    assert ok
    assert set(entries) == set(rp.ENTRIES)
    for eq in ("13", "14", "15"):
        assert isinstance(rp.corrected_latex(eq), str)
    with pytest.raises(ValueError, match="equation"):
        rp.corrected_latex("12")


# --- eq. 16 ---------------------------------------------------------------------------------


@pytest.mark.slow
def test_eq16_proofs() -> None:
    p = pc.proofs()
    assert all(p.values()), p


def test_eq16_centroid_readings() -> None:
    # the exact counterexample first (the verdict refuses to be issued without it) ...
    cx = pc.centroid_counterexample()
    assert cx["centroid_reading"] != cx["centre"]
    assert cx["weighted_centroid"] == cx["centre"] == cx["average"]
    # ... then what the verdict says of the centroid readings
    (v,) = pc.verdicts()
    assert v.equation == "16" and v.verdict == "holds"
    assert "centroid" in v.why and "λ-weighted" in v.why


@pytest.mark.parametrize("seed", SEEDS)
def test_centroid_reading_fails_and_defect_matches_fractions(seed: int) -> None:
    config = rational_configuration(seed)
    sub = config.substitution()
    reading = [_fr(v) for v in pc.centroid_reading().xreplace(sub)]
    X0 = [_fr(v) for v in config.centre]
    # defect (1/3) R Σ (λ_i − λ̄)(v_i − v̄) computed in Fractions
    lams = [_fr(v) for v in config.scales]
    imgs = [[_fr(x), _fr(y)] for x, y in config.image]
    lbar = sum(lams) / 3
    vbar = [sum(p[k] for p in imgs) / 3 for k in range(2)]
    acc = [sum((lams[i] - lbar) * (imgs[i][k] - vbar[k]) for i in range(3)) for k in range(2)]
    acc.append(Fraction(0))
    R = [[_fr(config.rotation[r, q]) for q in range(3)] for r in range(3)]
    defect = [sum(R[r][q] * acc[q] for q in range(3)) / 3 for r in range(3)]
    assert [reading[k] - X0[k] for k in range(3)] == defect
    assert any(defect)
    assert tuple(pc.weighted_centroid_form().xreplace(sub)) == config.centre
    assert tuple(pc.centre_average().xreplace(sub)) == config.centre


def test_centroid_reading_exact_for_equal_scales() -> None:
    base = rational_configuration(3)
    lam = base.scales[0]
    config = Configuration(base.cayley, base.centre, (lam,) * 3, base.image, base.camera_constant)
    assert tuple(pc.centroid_reading().xreplace(config.substitution())) == config.centre


# --- exact end to end -----------------------------------------------------------------------


@pytest.mark.parametrize("seed", SEEDS)
def test_exact_end_to_end_recovery(seed: int) -> None:
    config = rational_configuration(seed)
    r = pc.resect(config)
    assert r.eq12_residuals == (0, 0, 0)
    assert r.cayley == config.cayley
    assert all(v == 0 for v in r.observation_residual)
    assert r.centres == (config.centre,) * 3
    assert r.centre == config.centre
    assert all(isinstance(v, sp.Rational) for v in r.cayley + r.centre)


@pytest.mark.parametrize("seed", SEEDS)
def test_printed_chain_returns_mirror_rotation(seed: int) -> None:
    config = rational_configuration(seed)
    r = pc.resect(config, form="printed")
    assert r.cayley != config.cayley
    # printed 13 is consistent on exact data (residual 0) but with R' = R H M
    assert all(v == 0 for v in r.observation_residual)
    R_p = rotation_matrix().xreplace(dict(zip(s.CAYLEY, r.cayley, strict=True)))
    assert (R_p - rp.mirror_rotation(config)).applyfunc(sp.cancel) == sp.zeros(3)
    # the three printed eq.-16 centres disagree, and none is the truth
    assert len(set(r.centres)) == 3 and config.centre not in r.centres
    assert r.centroid_centre != config.centre and r.centre != config.centre
    # with the image vector (x, y, +z) the printed rotation is consistent: mirrored centre
    for (xi, yi), lam, P in zip(config.image, config.scales, config.objects, strict=True):
        c = sp.Matrix(P) - lam * R_p * sp.Matrix([xi, yi, config.camera_constant])
        assert tuple(c) == pc.mirror_centre(config)


# --- rank and conditioning ------------------------------------------------------------------


def test_rank_identities() -> None:
    assert all(rp.rank_identities().values())


def test_collinear_points_make_normal_matrix_singular() -> None:
    config = rp.collinear_configuration(1)
    P = [sp.Matrix(p) for p in config.objects]
    assert (P[1] - P[0]).cross(P[2] - P[0]) == sp.zeros(3, 1)
    data = rp.data_substitution(config)
    N = rp.normal_matrix().xreplace(data)
    assert N.rank() == 2
    (null,) = N.nullspace()
    w = rp.pair_vectors((1, 2))[2].xreplace(data)
    assert null.cross(w) == sp.zeros(3, 1)  # the null direction is the common w direction
    with pytest.raises(ValueError, match="config"):
        rp.solve_rotation_parameters(data)


@pytest.mark.parametrize("theta", [0.0, 1.0, 2.5, 3.1])
def test_spectrum_formula_matches_numpy(theta: float) -> None:
    data = rp.synthetic_data(theta, (1.0, 1.0, 1.0), 0.7)
    N = rp.numeric_normal_matrix(data)
    eig, kappa = rp.normal_spectrum(rp.numeric_w(data))
    np.testing.assert_allclose(np.sort(np.linalg.eigvalsh(N)), np.sort(eig), rtol=1e-9)
    assert kappa == pytest.approx(np.linalg.cond(N), rel=1e-7)


def test_conditioning_laws() -> None:
    # κ ~ C / cos²(θ/2) towards 180° (generic axis), κ ~ C / flatness² towards collinear
    k = [rp.condition_number(t) * np.cos(t / 2) ** 2 for t in (3.1, 3.13, 3.14)]
    assert k[0] == pytest.approx(k[2], rel=0.01) and rp.condition_number(3.14) > 1e6
    f = [rp.condition_number(0.5, (1, 1, 1), e) * e**2 for e in (1e-2, 1e-3)]
    assert f[0] == pytest.approx(f[1], rel=0.01)
    # axis normal to the plane of the λ_i v_i: κ independent of θ
    n = rp.bundle_plane_normal()
    assert rp.condition_number(3.14, n) == pytest.approx(rp.condition_number(0.0, n), rel=1e-6)


def test_bad_input_raises_value_error() -> None:
    with pytest.raises(ValueError, match="theta"):
        rp.synthetic_data(np.pi)
    with pytest.raises(ValueError, match="axis"):
        rp.synthetic_data(1.0, (0.0, 0.0, 0.0))
    with pytest.raises(ValueError, match="form"):
        pc.resect(rational_configuration(0), form="bogus")
    with pytest.raises(ValueError, match="config"):
        pc.resect(None)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="data"):
        rp.solve_rotation_parameters({})
    with pytest.raises(ValueError, match="w"):
        rp.normal_spectrum(np.full((3, 3), np.nan))
    with pytest.raises(ValueError, match="i"):
        pc.centre_from_point(4)


# --- verdicts are stable --------------------------------------------------------------------


@pytest.mark.slow
def test_verdicts_stable() -> None:
    got = {v.equation: v.verdict for v in rp.verdicts() + pc.verdicts()}
    assert got == {"13": "erratum", "14": "erratum", "15": "erratum", "16": "holds"}
    # recomputed from scratch (every cache of the modules behind them cleared), identical
    first = [v.as_json() for v in rp.verdicts() + pc.verdicts()]
    clear_caches(collinearity, sf, rp, pc)
    assert [v.as_json() for v in rp.verdicts() + pc.verdicts()] == first


@pytest.fixture
def fresh_rp(monkeypatch: pytest.MonkeyPatch):
    """A monkeypatch whose patches, and the verdicts cached under them, are gone afterwards."""
    yield monkeypatch
    monkeypatch.undo()
    rp._verdicts.cache_clear()


def test_a_stated_fact_that_fails_stops_the_verdicts(fresh_rp: pytest.MonkeyPatch) -> None:
    """The errata texts of eqs. 13–15 state facts (printed 14 = AᵀA of printed 13, ...):
    if one did not hold, no verdict is issued."""
    monkeypatch = fresh_rp
    real = rp.comparison()
    for claim in rp.CLAIMS:
        monkeypatch.setattr(rp, "comparison", lambda claim=claim: {**real, claim: False})
        rp._verdicts.cache_clear()
        with pytest.raises(RuntimeError, match="a stated fact does not hold"):
            rp.verdicts()
    monkeypatch.undo()
    rp._verdicts.cache_clear()
    monkeypatch.setattr(rp, "_printed_is_mirror", lambda: False)
    with pytest.raises(RuntimeError, match="printed_solves_to_mirror"):
        rp.verdicts()
    monkeypatch.undo()
    rp._verdicts.cache_clear()


def test_normal_spectrum_needs_closing_w() -> None:
    with pytest.raises(ValueError, match=r"^w: the three w_ij must sum to zero"):
        rp.normal_spectrum(np.eye(3))


# --- independent references: OpenCV and PoseLib P3P -----------------------------------------


def _float_pose(r: pc.Resection) -> tuple[np.ndarray, np.ndarray]:
    R = rotation_matrix().xreplace(dict(zip(s.CAYLEY, r.cayley, strict=True)))
    return np.array(R, dtype=float), np.array([float(v) for v in r.centre])


@pytest.mark.parametrize("seed", SEEDS)
@pytest.mark.slow
def test_exact_recovery_matches_opencv_and_poselib(seed: int) -> None:
    config = rational_configuration(seed)
    R, X0 = _float_pose(pc.resect(config))
    z = float(config.camera_constant)
    obj = np.array([[float(v) for v in p] for p in config.objects])
    # our camera frame is (x, y, −z); OpenCV looks along +z with v downwards: D = diag(1, −1, −1)
    img = np.array([[float(x), -float(y)] for x, y in config.image])
    K = np.array([[z, 0, 0], [0, z, 0], [0, 0, 1.0]])
    _, rvecs, tvecs = cv2.solveP3P(
        obj.reshape(-1, 1, 3), img.reshape(-1, 1, 2), K, None, flags=cv2.SOLVEPNP_P3P
    )
    D = np.diag([1.0, -1.0, -1.0])
    cv_err = []
    for rv, tv in zip(rvecs, tvecs, strict=True):
        R_cv = cv2.Rodrigues(rv)[0]
        cv_err.append(max(np.abs((D @ R_cv).T - R).max(), np.abs(-R_cv.T @ tv.ravel() - X0).max()))
    assert min(cv_err) < 1e-8 * max(1.0, np.abs(X0).max())
    bearings = [np.array([float(x), float(y), -z]) for x, y in config.image]
    sols = poselib.p3p([b / np.linalg.norm(b) for b in bearings], list(obj))
    pl_err = [max(np.abs(p.R.T - R).max(), np.abs(p.center() - X0).max()) for p in sols]
    assert min(pl_err) < 1e-8 * max(1.0, np.abs(X0).max())
