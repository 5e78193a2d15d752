"""n-point resection: exact recovery, OpenCV agreement, real data, RANSAC, bad input.

Independent references: OpenCV ``cv2.solvePnP`` with ``SOLVEPNP_ITERATIVE`` (its own
initialisation and Levenberg–Marquardt) after the axis flip of :mod:`resection.pose`
(checked here through ``cv2.projectPoints``), the classical method from textbook approximate
values, and an independent published solver run on the Mikhail–Bethel–McGlone data.
"""

from __future__ import annotations

import cv2
import numpy as np
import pytest
import sympy as sp
from helpers import load_textbook

from derivations.configurations import rational_configuration
from resection import Pose, resect, resect_classical, rotations
from resection.classical import image_residuals, reproject
from resection.n_point import refine, triple_scores
from resection.studies import opencv_resection, textbook_approximations

Z = 150.0


def _scene(seed: int, n: int = 10, spin: float = 0.3, depth: tuple = (8.0, 11.0)):
    """Random pose and points in front of the camera (eq. 1 forward)."""
    rng = np.random.default_rng(seed)
    axis = rng.normal(size=3)
    rot = rotations.axis_angle_to_matrix(axis, spin * np.pi * rng.uniform(0.2, 1.0))
    centre = rng.uniform(-300, 300, 3)
    xy = rng.uniform(-90, 90, (n, 2))
    lam = rng.uniform(*depth, n)
    objects = centre + lam[:, None] * (np.c_[xy, np.full(n, -Z)] @ rot.T)
    return xy, objects, rot, centre


def _camera(z: float) -> np.ndarray:
    return np.array([[z, 0.0, 0.0], [0.0, z, 0.0], [0.0, 0.0, 1.0]])


def _to_pixels(image: np.ndarray) -> np.ndarray:
    """Eq. 1's image (x right, y up) → OpenCV pixels (u right, v down), principal point 0."""
    return np.c_[image[:, 0], -image[:, 1]]


# -------------------------------------------------------------------- conventions


@pytest.mark.parametrize("seed", range(3))
def test_axis_flip_to_opencv_projects_the_same_image(seed: int) -> None:
    xy, objects, rot, centre = _scene(seed)
    rvec, tvec = Pose(rot, centre).to_opencv()
    pix, _ = cv2.projectPoints(objects, rvec, tvec, _camera(Z), None)
    assert np.abs(pix.reshape(-1, 2) - _to_pixels(xy)).max() < 1e-9
    ours, lam = reproject(rot, centre, objects, Z)
    assert np.abs(ours - xy).max() < 1e-10 and np.all(lam > 0)


def _exact_projection(rotation: sp.Matrix, centre, point, z) -> tuple[sp.Rational, ...]:
    """(x, y, λ) of eq. 1 in exact arithmetic: solve X − X0 = λ R (x, y, −z) for (λx, λy, λ)
    (a linear solve, not Rᵀ; R is exact)."""
    v = rotation.LUsolve(sp.Matrix(point) - sp.Matrix(centre))  # = λ (x, y, −z)
    lam = -v[2] / z
    return v[0] / lam, v[1] / lam, lam


@pytest.mark.parametrize("seed", range(6))
def test_reproject_against_exact_rational_instances_of_eq1(seed: int) -> None:
    # exact instances of eq. 1 (rational Cayley rotation, centre, λ, image, z): object points
    # built forward by X = X0 + λ R (x, y, −z); the projection must return (x, y) and λ
    cfg = rational_configuration(seed)
    rot = np.array(cfg.rotation, dtype=float)
    centre, objects = np.array(cfg.centre, dtype=float), np.array(cfg.objects, dtype=float)
    z = float(cfg.camera_constant)
    xy, lam = reproject(rot, centre, objects, z)
    np.testing.assert_allclose(xy, np.array(cfg.image, dtype=float), rtol=1e-13, atol=1e-13)
    np.testing.assert_allclose(lam, np.array(cfg.scales, dtype=float), rtol=1e-13)
    # residuals of eq. 1 at that pose: observed − computed, zero here, and their sign
    shifted = np.array(cfg.image, dtype=float) + np.array([0.25, -0.5])
    v, _ = image_residuals(rot, centre, shifted, objects, z)
    np.testing.assert_allclose(v, np.tile([0.25, -0.5], (3, 1)), atol=1e-12)


def test_reproject_batched_poses_and_points_behind_against_exact_projection() -> None:
    # poses (m, 3, 3), (m, 3) against one point set, each pose checked exactly; one point is
    # put behind the camera of pose 0 at λ = −3 (it must come out negative, not dropped)
    cfgs = [rational_configuration(seed) for seed in range(4)]
    base = cfgs[0]
    behind = tuple(
        sp.Matrix(base.centre) - 3 * base.rotation * sp.Matrix([1, 2, -base.camera_constant])
    )
    points = [*base.objects, behind, *cfgs[1].objects]
    z = base.camera_constant
    ref = np.array(
        [[_exact_projection(c.rotation, c.centre, p, z) for p in points] for c in cfgs],
        dtype=float,
    )
    rot = np.array([np.array(c.rotation, dtype=float) for c in cfgs])
    centre = np.array([np.array(c.centre, dtype=float) for c in cfgs])
    xy, lam = reproject(rot, centre, np.array(points, dtype=float), float(z))
    assert xy.shape == (4, 7, 2) and lam.shape == (4, 7)
    np.testing.assert_allclose(lam, ref[..., 2], rtol=1e-12)
    np.testing.assert_allclose(xy, ref[..., :2], rtol=1e-12, atol=1e-12)
    assert lam[0, 3] == pytest.approx(-3.0, rel=1e-14) and np.all(lam[0, :3] > 0)


# ----------------------------------------------------------------- exact recovery


@pytest.mark.parametrize("seed", range(6))
@pytest.mark.parametrize("n", [4, 5, 12])
def test_noise_free_recovery(seed: int, n: int) -> None:
    xy, objects, rot, centre = _scene(seed, n=n, spin=1.0)
    res = resect(xy, objects, Z)
    assert res.converged
    assert np.abs(res.rotation - rot).max() < 1e-9
    assert np.linalg.norm(res.centre - centre) < 1e-9 * 1000
    assert np.abs(res.residuals).max() < 1e-9
    assert res.residuals.shape == (n, 2) and res.covariance.shape == (6, 6)
    assert len(res.scales) == n and all(v > 0 for v in res.scales)


def test_gimbal_lock_pose_is_recovered() -> None:
    xy, objects, _, _ = _scene(1, n=8)
    rot = rotations.opk_to_matrix([0.3, np.pi / 2, -0.2])  # φ = 90°: ω-φ-κ singular
    centre = np.array([10.0, 20.0, 30.0])
    lam = np.random.default_rng(2).uniform(5, 9, 8)
    objects = centre + lam[:, None] * (np.c_[xy, np.full(8, -Z)] @ rot.T)
    res = resect(xy, objects, Z)
    assert np.abs(res.rotation - rot).max() < 1e-9
    assert np.linalg.norm(res.centre - centre) < 1e-7


@pytest.mark.parametrize("n", [4, 30, 400])
def test_planar_control_and_many_points(n: int) -> None:
    # exactly planar object points (flat terrain) and n above the exhaustive-triple limit
    rng = np.random.default_rng(n)
    rot = rotations.opk_to_matrix([0.02, -0.03, 2.0])
    centre = np.array([100.0, 200.0, 1500.0])
    xy = rng.uniform(-90, 90, (n, 2))
    rays = np.c_[xy, np.full(n, -Z)] @ rot.T
    objects = centre + (-centre[2] / rays[:, 2])[:, None] * rays
    assert np.ptp(objects[:, 2]) < 1e-9
    res = resect(xy, objects, Z)
    assert np.abs(res.rotation - rot).max() < 1e-9
    assert np.linalg.norm(res.centre - centre) < 1e-6


def test_random_triples_have_distinct_indices() -> None:
    from resection.n_point import _random_triples

    t = _random_triples(5, 1000, np.random.default_rng(0))
    assert t.shape == (1000, 3)
    assert np.all((t[:, 0] != t[:, 1]) & (t[:, 1] != t[:, 2]) & (t[:, 0] != t[:, 2]))
    assert set(np.unique(t)) == {0, 1, 2, 3, 4}


def test_principal_point_is_subtracted() -> None:
    xy, objects, rot, _ = _scene(4)
    pp = np.array([0.7, -1.3])
    res = resect(xy + pp, objects, Z, principal_point=pp)
    assert np.abs(res.rotation - rot).max() < 1e-9
    assert np.abs(res.residuals).max() < 1e-9


def test_direct_pose_without_refinement_fits_its_triple() -> None:
    xy, objects, _, _ = _scene(5, n=9)
    noisy = xy + np.random.default_rng(0).normal(0, 0.01, xy.shape)
    direct = resect(noisy, objects, Z, refine_pose=False)
    refined = resect(noisy, objects, Z)
    assert direct.iterations == 0 and refined.iterations >= 1
    # the P3P pose reproduces (to rounding) the three points of some triple exactly
    err = np.linalg.norm(direct.residuals, axis=1)
    assert np.sort(err)[2] < 1e-9
    # least squares over all points fits better than the three-point pose
    assert np.sum(refined.residuals**2) < np.sum(direct.residuals**2)


# ------------------------------------------------------------------------ OpenCV


@pytest.mark.parametrize("seed", range(8))
def test_agrees_with_opencv_solvepnp_iterative_on_noisy_data(seed: int) -> None:
    xy, objects, _, centre = _scene(seed, n=15, spin=0.8)
    noisy = xy + np.random.default_rng(100 + seed).normal(0, 0.02, xy.shape)
    ours = resect(noisy, objects, Z)
    cv = opencv_resection(noisy, objects, Z)
    assert ours.converged
    assert np.abs(ours.rotation - cv.rotation).max() < 1e-7
    # OpenCV's LM stops at its own tolerance: agreement to 1e-7 of the object distance
    depth = np.linalg.norm(objects.mean(axis=0) - centre)
    assert np.linalg.norm(ours.centre - cv.centre) < 1e-7 * depth
    # same minimum: our cost is not larger than OpenCV's
    cv_residuals, _ = image_residuals(cv.rotation, cv.centre, noisy, objects, Z)
    assert np.sum(ours.residuals**2) <= np.sum(cv_residuals**2) * (1 + 1e-9)


REAL = [
    "textbook_zhang_photogrammetry_2009.json",
    "textbook_mikhail_bethel_mcglone_2001.json",
    "textbook_wolf_dewitt_resect_sample.json",
]


@pytest.mark.parametrize("name", REAL)
def test_real_data_agree_with_opencv_and_the_classical_method(name: str) -> None:
    d, image, objects = load_textbook(name)
    z = d["camera_constant"]
    ours = resect(image, objects, z, principal_point=d["principal_point"])
    assert ours.converged and ours.sigma0 is not None
    c0, a0 = textbook_approximations(image, objects, z)
    cv = opencv_resection(image, objects, z, guess=Pose(rotations.opk_to_matrix(a0), c0))
    spread = np.sqrt(np.mean(np.sum((objects - objects.mean(axis=0)) ** 2, axis=1)))
    assert np.abs(ours.rotation - cv.rotation).max() < 1e-7
    assert np.linalg.norm(ours.centre - cv.centre) < 1e-7 * spread
    start = d.get("approximate_values")
    if start is None:
        start = {"centre": c0, "omega_phi_kappa_rad": a0}
    cl = resect_classical(image, objects, z, start["centre"], start["omega_phi_kappa_rad"])
    assert cl.converged and cl.iterations >= 3
    assert np.abs(ours.rotation - cl.rotation).max() < 1e-9
    assert np.linalg.norm(ours.centre - cl.centre) < 1e-8 * spread
    # a-posteriori precision is that of measured photo coordinates: micrometres to 0.02 mm
    assert 1e-4 < ours.sigma0 < 0.02


def test_mikhail_data_reproduce_the_independent_published_solution() -> None:
    d, image, objects = load_textbook("textbook_mikhail_bethel_mcglone_2001.json")
    ref = d["third_party_result"]
    res = resect(image, objects, d["camera_constant"])
    # that solver (scipy leastsq) stops at ~1e-8 relative: compare at 1 mm and 1e-8 rad
    assert np.abs(res.centre - ref["centre"]).max() < 1e-3
    assert np.abs(res.opk - ref["omega_phi_kappa_rad"]).max() < 1e-8
    assert np.sum(res.residuals**2) == pytest.approx(ref["sum_squared_residuals_mm2"], rel=1e-9)


# ------------------------------------------------------------------------- RANSAC


def test_ransac_rejects_blunders_deterministically() -> None:
    xy, objects, _, centre = _scene(9, n=20, spin=0.5)
    rng = np.random.default_rng(3)
    noisy = xy + rng.normal(0, 0.005, xy.shape)
    blunders = np.array([2, 7, 11, 15])
    noisy[blunders] += rng.choice([-1, 1], (4, 2)) * rng.uniform(2.0, 6.0, (4, 2))
    plain = resect(noisy, objects, Z)
    robust = resect(noisy, objects, Z, ransac=True)
    again = resect(noisy, objects, Z, ransac=True)
    expect = np.ones(20, dtype=bool)
    expect[blunders] = False
    assert np.array_equal(robust.inliers, expect)
    assert np.array_equal(robust.rotation, again.rotation)  # seeded: identical
    # the robust pose is the least-squares pose of the clean points alone
    clean = resect(noisy[expect], objects[expect], Z)
    assert np.abs(robust.rotation - clean.rotation).max() < 1e-10
    assert np.linalg.norm(robust.centre - clean.centre) < 1e-8
    assert np.linalg.norm(plain.centre - centre) > 10 * np.linalg.norm(robust.centre - centre)
    # residuals are reported for every point; the blunders stand out
    assert np.linalg.norm(robust.residuals[blunders], axis=1).min() > 1.0
    assert robust.sigma0 < 0.01


@pytest.mark.parametrize("ransac", [False, True])
def test_result_residuals_are_eq1_at_the_returned_pose_for_every_point(ransac: bool) -> None:
    # one residual computation per result: residuals, λ and σ0 are those of image_residuals
    # at the returned pose, for inliers and rejected points alike, bit for bit
    xy, objects, _, _ = _scene(9, n=20, spin=0.5)
    rng = np.random.default_rng(3)
    noisy = xy + rng.normal(0, 0.005, xy.shape)
    noisy[[2, 7]] += 4.0
    pp = np.array([0.3, -0.2])
    res = resect(noisy + pp, objects, Z, principal_point=pp, ransac=ransac)
    v, lam = image_residuals(res.rotation, res.centre, noisy + pp - pp, objects, Z)
    assert np.array_equal(res.residuals, v) and np.array_equal(res.scales, lam)
    used = v[res.inliers]
    assert res.sigma0 == np.sqrt(np.sum(used**2) / (2 * used.shape[0] - 6))
    assert res.inliers.sum() == (18 if ransac else 20)


# ------------------------------------------------------------------ triple scores


def test_triple_score_is_image_area_and_excludes_collinear_objects() -> None:
    image = np.array([[0.0, 0.0], [Z, 0.0], [0.0, Z], [Z, Z]])
    objects = np.array([[0.0, 0, 0], [1, 0, 0], [2, 0, 0], [0, 1, 1]])
    triples = np.array([[0, 1, 2], [0, 1, 3], [1, 2, 3]])
    s = triple_scores(image, objects, Z, triples)
    assert s[0] == -1.0  # object points 0, 1, 2 collinear
    assert s[1] == pytest.approx(0.5) and s[2] == pytest.approx(0.5)


def test_sigma0_uses_redundancy_2n_minus_6() -> None:
    xy, objects, _, _ = _scene(7, n=4)
    noisy = xy + np.random.default_rng(1).normal(0, 0.01, xy.shape)
    res = resect(noisy, objects, Z)
    assert res.sigma0 == pytest.approx(np.sqrt(np.sum(res.residuals**2) / 2), rel=1e-12)


# ---------------------------------------------------------------------- bad input


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"image_points": np.zeros((5, 3))}, "image_points"),
        ({"image_points": np.zeros((3, 2)), "object_points": np.eye(3)}, "image_points"),
        ({"object_points": np.zeros((4, 3))}, "object_points"),
        ({"object_points": np.ones((5, 2))}, "object_points"),
        ({"image_points": np.full((5, 2), np.inf)}, "image_points"),
        ({"object_points": np.full((5, 3), np.nan)}, "object_points"),
        ({"camera_constant": 0.0}, "camera_constant"),
        ({"camera_constant": -150.0}, "camera_constant"),
        ({"camera_constant": np.nan}, "camera_constant"),
        ({"principal_point": [0.0, 0.0, 0.0]}, "principal_point"),
        ({"object_points": [[0, 0, 0], [1, 1, 1], [2, 2, 2], [3, 3, 3], [4, 4, 4.0]]}, "object"),
        ({"ransac": True, "threshold": -1.0}, "threshold"),
        ({"threshold": 0.01}, "threshold: only used with ransac"),
        ({"ransac": True, "ransac_iterations": 0}, "ransac_iterations"),
        ({"max_iterations": 0}, "max_iterations"),
        ({"image_points": "abc"}, "image_points"),
    ],
)
def test_bad_input_raises_naming_the_argument(kwargs: dict, name: str) -> None:
    xy, objects, _, _ = _scene(0, n=5)
    args = {"image_points": xy, "object_points": objects, "camera_constant": Z}
    args.update(kwargs)
    with pytest.raises(ValueError, match=name):
        resect(**args)


@pytest.mark.parametrize("size", [1e-140, 1e-100, 1e100, 1e140])
def test_extreme_object_scales_within_the_accepted_range(size: float) -> None:
    # exact data scaled by `size` (the image does not change): the pose scales with it. Before
    # the triple areas were computed on pre-scaled values, 1e-140 and 1e-100 raised "no P3P
    # pose ... in front of the camera" (the areas underflowed: every triple looked collinear)
    xy, objects, rot, centre = _scene(3, n=8)
    res = resect(xy, objects * size, Z)
    assert res.converged
    assert np.abs(res.rotation - rot).max() < 1e-9
    assert np.abs(res.centre / size - centre).max() < 1e-9 * np.abs(centre).max()


@pytest.mark.parametrize("size", [1e-160, 1e160])
def test_object_scales_outside_the_range_are_refused(size: float) -> None:
    xy, objects, _, _ = _scene(3, n=8)
    with pytest.raises(ValueError, match=r"object_points: they span .* rescale"):
        resect(xy, (objects - objects.mean(axis=0)) * size, Z)


def test_inconsistent_data_raise_instead_of_a_bad_pose() -> None:
    _, objects, _, _ = _scene(0, n=6)
    # every image point at the principal point: no pose sees six distinct points there
    garbage = np.random.default_rng(0).uniform(-1, 1, (6, 2)) * 1e-9
    with pytest.raises(ValueError, match="image_points"):
        resect(garbage, objects, Z)


@pytest.mark.parametrize("seed", range(12))
def test_iteration_count_does_not_depend_on_the_last_bits_of_the_start(seed: int) -> None:
    # Starts that differ at the rounding level (as the two P3P backends' do) must give the
    # same iteration count and pose: the last, sub-tolerance step is taken without the cost
    # test, which at that size compares rounding errors (it flipped the count in 44 of 200
    # of notebook 07's photographs between the backends).
    xy, objects, _, _ = _scene(seed, n=8, spin=0.1)
    noisy = xy + np.random.default_rng(50 + seed).normal(0, 0.005, xy.shape)
    start = resect(noisy, objects, Z, refine_pose=False, backend="numpy")
    runs = []
    for k in range(4):
        nudge = rotations.opk_to_matrix(np.full(3, k * 1e-16))
        centre = start.centre * (1 + k * 2e-16)
        runs.append(refine(start.rotation @ nudge, centre, noisy, objects, Z))
    r0, c0, it0, ok0 = runs[0]
    assert ok0
    for r, c, it, ok in runs[1:]:
        assert ok and it == it0
        assert np.abs(r - r0).max() < 1e-12 and np.linalg.norm(c - c0) < 1e-9


@pytest.mark.parametrize("seed", range(40))
def test_largest_scores_are_the_stable_sort_prefix(seed: int) -> None:
    from resection.n_point import _largest

    rng = np.random.default_rng(seed)
    n = int(rng.integers(1, 60))
    score = rng.integers(-1, 4, n).astype(float)  # many ties
    if seed % 4 == 0:
        score[rng.integers(0, n, 3)] = np.nan
    for k in (1, 4, 10):
        want = np.argsort(-score, kind="stable")[:k]
        assert np.array_equal(_largest(score, k), want), (score, k)


@pytest.mark.parametrize("rows", [(0, 3), (1, 3), (2, 4), (4, 5)])
@pytest.mark.parametrize("method", ["resect", "ransac", "classical"])
def test_a_repeated_object_point_is_refused(rows: tuple[int, int], method: str) -> None:
    # four or more rows holding the same point twice: with three distinct points the data
    # cannot choose among P3P's poses, and any fit "converges" with σ0 ≈ 0
    from resection import studies

    image, objects, _, centre = studies.aerial_scene(np.random.default_rng(3), n=6)
    i, j = rows
    refused = rf"^object_points: rows {i + 1} and {j + 1} coincide "
    objects[j] = objects[i]
    image[j] = image[i] + 0.001  # even a second observation of the same point
    if method == "classical":
        with pytest.raises(ValueError, match=refused):
            resect_classical(image, objects, 153.0, centre, np.zeros(3))
        return
    with pytest.raises(ValueError, match=refused):
        n = max(j + 1, 4)
        resect(image[:n], objects[:n], 153.0, ransac=method == "ransac")


def test_repeated_rows_sees_signed_zeros_alike_and_nothing_else() -> None:
    from resection.classical import repeated_rows

    assert repeated_rows(np.array([[0.0, 1.0, 2.0], [-0.0, 1.0, 2.0]])) == (0, 1)
    assert repeated_rows(np.array([[1.0, 2, 3], [1, 2, 3 + 2e-16 * 3], [4, 5, 6]])) is None
    assert repeated_rows(np.array([[1.0, 2, 3], [4, 5, 6], [7, 8, 9], [4, 5, 6]])) == (1, 3)
