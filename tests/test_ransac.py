"""resect(ransac=True): the adaptive stopping rule, the local optimisation, the mirror-image
check, and accuracy against OpenCV's solvePnPRansac on the same correspondences."""

from __future__ import annotations

import math

import cv2
import numpy as np
import pytest

import resection
from resection import Camera, studies
from resection.bench_resect import synthetic_view
from resection.n_point import CHUNK, _ransac_search, required_draws

CAM = Camera(1000.0, 1000.0, 640.0, 480.0, y_axis="down")
K = np.array([[1000.0, 0, 640.0], [0, 1000.0, 480.0], [0, 0, 1]])


def _angle(a: np.ndarray, b: np.ndarray) -> float:
    return math.degrees(math.acos(min(1.0, (np.trace(a.T @ b) - 1) / 2)))


def test_required_draws_is_the_fischler_bolles_count() -> None:
    # k = log(1 − p) / log(1 − w³): w = 0.5, p = 0.99 → log(0.01) / log(0.875) = 34.49
    assert required_draws(0.5, 0.99) == pytest.approx(34.4875, abs=1e-4)
    assert required_draws(1.0, 0.99) == 1.0
    assert required_draws(0.0, 0.99) == math.inf


@pytest.mark.parametrize("outliers", [0.0, 0.5])
def test_search_stops_by_confidence(outliers: float) -> None:
    view = synthetic_view(200, np.random.default_rng(2), CAM, outliers=outliers)
    image = CAM.image_coordinates(view.pixels)
    rng = np.random.default_rng(0)
    *_, inl, draws = _ransac_search(image, view.objects, 1000.0, 4.0, 0.99, 10_000, rng, "auto")
    w = inl.sum() / 200
    assert inl.sum() <= view.good.sum() + 2  # (a blunder may land within 2 px by chance)
    assert draws >= required_draws(w, 0.99)
    assert draws < required_draws(w, 0.99) + CHUNK  # stopped within one chunk of the rule
    if outliers == 0.0:
        assert draws == CHUNK


def test_local_optimisation_gives_the_least_squares_pose_of_the_inliers() -> None:
    view = synthetic_view(300, np.random.default_rng(3), CAM, outliers=0.3)
    res = resection.resect(view.pixels, view.objects, camera=CAM, ransac=True, threshold=2.0)
    assert res.converged
    again = resection.resect(view.pixels[res.inliers], view.objects[res.inliers], camera=CAM)
    assert np.abs(res.rotation - again.rotation).max() < 1e-12
    assert np.linalg.norm(res.centre - again.centre) < 1e-10
    # the inlier set is the threshold's at the returned pose
    err = np.linalg.norm(res.residuals, axis=1)
    assert np.array_equal(res.inliers, err <= 2.0)


def test_majority_of_blunders_is_not_mistaken_for_a_mirror_image() -> None:
    view = synthetic_view(300, np.random.default_rng(4), CAM, outliers=0.6)
    res = resection.resect(view.pixels, view.objects, camera=CAM, ransac=True, threshold=2.0)
    assert res.converged and res.inliers.sum() < 150
    assert _angle(res.rotation, view.pose.rotation) < 0.1


def test_accuracy_equal_or_better_than_opencv_ransac() -> None:
    rng = np.random.default_rng(5)
    ours, theirs = [], []
    for _ in range(24):
        view = synthetic_view(200, rng, CAM, outliers=0.3)
        res = resection.resect(
            view.pixels, view.objects, camera=CAM, ransac=True, threshold=2.0, confidence=0.99
        )
        ok, rvec, tvec, _ = cv2.solvePnPRansac(
            view.objects, view.pixels, K, None, iterationsCount=10_000, reprojectionError=2.0,
            confidence=0.99, flags=cv2.SOLVEPNP_ITERATIVE,
        )  # fmt: skip
        assert ok
        cv = resection.Pose.from_opencv(rvec, tvec)
        ours.append(np.linalg.norm(res.centre - view.pose.centre))
        theirs.append(np.linalg.norm(cv.centre - view.pose.centre))
    # both end in least squares on their inliers: the same estimator up to which blunders fall
    # within the threshold by chance, so "equal" is within 5 % in RMS over the views
    assert np.sqrt(np.mean(np.square(ours))) <= 1.05 * np.sqrt(np.mean(np.square(theirs)))


@pytest.mark.slow
def test_ransac_takes_a_large_image_with_default_arguments() -> None:
    # 70,000 points: the memory cap once assumed every draw scored at once and refused them
    rng = np.random.default_rng(21)
    image, objects, _, centre = studies.aerial_scene(rng, n=70_000)
    image = image + rng.normal(0, 0.002, image.shape)
    fit = resection.resect(image, objects, studies.AERIAL["z"], ransac=True)
    assert fit.converged and fit.inliers.mean() > 0.99
    assert np.linalg.norm(fit.centre - centre) < 0.05
