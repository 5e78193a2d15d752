"""The camera model: undistortion against OpenCV, axis conventions, the camera= keyword, and
the y-down mistake caught."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

import resection
from resection import Camera
from resection.bench_resect import synthetic_view

CAM = Camera(1200.0, 1180.0, 640.3, 480.7, -0.28, 0.09, 0.0012, -0.0008, -0.012, y_axis="down")
K = np.array([[CAM.fx, 0, CAM.cx], [0, CAM.fy, CAM.cy], [0, 0, 1.0]])
D = np.array([CAM.k1, CAM.k2, CAM.p1, CAM.p2, CAM.k3])


def _grid() -> np.ndarray:
    u, v = np.meshgrid(np.linspace(0, 1280, 17), np.linspace(0, 960, 13))
    return np.stack([u.ravel(), v.ravel()], -1)


def _ideal_pixels(cam: Camera, pixels: np.ndarray) -> np.ndarray:
    norm = np.stack([(pixels[:, 0] - cam.cx) / cam.fx, (pixels[:, 1] - cam.cy) / cam.fy], -1)
    und = cam.undistort(norm)
    return np.stack([cam.cx + cam.fx * und[:, 0], cam.cy + cam.fy * und[:, 1]], -1)


def test_undistortion_matches_opencv_on_a_grid() -> None:
    pix = _grid()
    # OpenCV iterates a fixed-point scheme; run it to convergence (its default 5 steps stop
    # 0.1 px short at these corners)
    crit = (cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, 1000, 1e-30)
    ref = cv2.undistortPoints(pix.reshape(-1, 1, 2), K, D, None, K, criteria=crit).reshape(-1, 2)
    assert np.abs(_ideal_pixels(CAM, pix) - ref).max() < 1e-10


def test_distortion_matches_opencv_projection() -> None:
    rng = np.random.default_rng(0)
    ideal = rng.uniform(-0.5, 0.5, (200, 2))
    rays = np.concatenate([ideal, np.ones((200, 1))], axis=1)
    ref = cv2.projectPoints(rays, np.zeros(3), np.zeros(3), K, D)[0].reshape(-1, 2)
    d = CAM.distort(ideal)
    mine = np.stack([CAM.cx + CAM.fx * d[:, 0], CAM.cy + CAM.fy * d[:, 1]], -1)
    assert np.abs(mine - ref).max() < 1e-9


def test_round_trips() -> None:
    pix = _grid()
    assert np.abs(CAM.measurements(CAM.image_coordinates(pix)) - pix).max() < 1e-10
    rng = np.random.default_rng(1)
    ideal = rng.uniform(-0.5, 0.5, (500, 2))
    assert np.abs(CAM.undistort(CAM.distort(ideal)) - ideal).max() * CAM.fx < 1e-10


def test_image_coordinates_are_eq1s_frame() -> None:
    # no distortion, fx = fy: x = u − cx, y = cy − v (y flipped), camera constant fx
    cam = Camera(1000.0, 1000.0, 640.0, 480.0, y_axis="down")
    pix = np.array([[700.0, 400.0], [100.0, 900.0]])
    assert np.array_equal(cam.image_coordinates(pix), [[60.0, 80.0], [-540.0, -420.0]])
    up = Camera.photogrammetric(152.0, (0.5, -0.25))
    assert np.allclose(up.image_coordinates(pix), pix - [0.5, -0.25], rtol=0, atol=1e-12)
    assert up.camera_constant == 152.0
    # fy ≠ fx: y is rescaled to the camera constant fx (the ray direction is kept)
    aniso = Camera(1000.0, 500.0, 0.0, 0.0, y_axis="down")
    assert np.array_equal(aniso.image_coordinates([[10.0, 10.0]]), [[10.0, -20.0]])


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"y_axis": "left"}, "^y_axis"),
        ({"y_axis": "down", "fx": 0.0}, "^fx, fy"),
        ({"y_axis": "down", "k1": np.nan}, "^k1"),
    ],
)
def test_bad_camera(kwargs: dict, match: str) -> None:
    base = {"fx": 1000.0, "fy": 1000.0, "cx": 0.0, "cy": 0.0}
    with pytest.raises(ValueError, match=match):
        Camera(**{**base, **kwargs})


def test_y_axis_has_no_default() -> None:
    with pytest.raises(TypeError):
        Camera(1000.0, 1000.0, 0.0, 0.0)  # type: ignore[call-arg]


def test_undistortion_outside_the_lens_field_is_refused() -> None:
    # k1 < 0: the radial map r(1 + k1 r²) folds back at r² = −1/(3 k1); beyond its maximum
    # there is no preimage
    cam = Camera(1000.0, 1000.0, 0.0, 0.0, k1=-0.3, y_axis="down")
    with pytest.raises(ValueError, match=r"^image_points: undistortion of point 2"):
        cam.image_coordinates([[10.0, 0.0], [2000.0, 0.0]])


def _radial_fold(cam: Camera) -> float:
    """The first radius where d(r · radial)/dr or radial changes sign, by a fine scan (an
    independent check of the cubic roots of Camera.in_field)."""
    r = np.linspace(0.0, 10.0, 2_000_001)
    u = r * r
    radial = 1 + u * (cam.k1 + u * (cam.k2 + u * cam.k3))
    stretch = 1 + u * (3 * cam.k1 + u * (5 * cam.k2 + u * 7 * cam.k3))
    bad = np.flatnonzero((radial <= 0) | (stretch <= 0))
    return float(r[bad[0]]) if bad.size else np.inf


def test_the_example_beyond_the_fold_is_refused() -> None:
    # r · radial(r) rises to 0.758 at r = 1.02, falls, and with k3 > 0 rises again: the
    # measurement 0.9 has a preimage at r = 2.92 on the far branch, which is not its point
    cam = Camera(1000.0, 1000.0, 0.0, 0.0, k1=-0.12, k2=-0.14, k3=0.017, y_axis="down")
    with pytest.raises(ValueError, match=r"^image_points: undistortion of point 2 lands beyond"):
        cam.undistort([[0.3, 0.0], [0.9, 0.0]])
    for radius in (0.76, 0.8, 0.9, 1.5):
        with pytest.raises(ValueError, match=r"^image_points: undistortion of point 1"):
            cam.undistort([[radius, 0.0]])
    assert np.hypot(*cam.undistort([[0.7, 0.0]])[0]) < 1.0206


@pytest.mark.parametrize("seed", range(6))
@pytest.mark.slow
def test_no_undistorted_point_lies_beyond_a_fold(seed: int) -> None:
    # random radial and tangential lenses, measurements swept from the centre far past the
    # field: each comes back inside the field reproducing its measurement, or is refused
    rng = np.random.default_rng(seed)
    for _ in range(6):
        k1, k2, k3 = rng.uniform(-0.5, 0.05), rng.uniform(-0.3, 0.2), rng.uniform(0.0, 0.1)
        p1, p2 = rng.uniform(-2e-3, 2e-3, 2) if seed % 2 else (0.0, 0.0)
        cam = Camera(800.0, 800.0, 0.0, 0.0, k1=k1, k2=k2, k3=k3, p1=p1, p2=p2, y_axis="down")
        fold = _radial_fold(cam)
        if not (p1 or p2):
            assert np.sqrt(cam._field_radius2()) == pytest.approx(fold, abs=1e-5)
        angle = rng.uniform(-np.pi, np.pi, 400)
        radius = np.linspace(0.0, 2.5, 400)
        measured = np.stack([radius * np.cos(angle), radius * np.sin(angle)], -1)
        for m in measured:
            try:
                ideal = cam.undistort(m[None])[0]
            except ValueError:
                continue
            assert cam.in_field(ideal[0], ideal[1])
            assert np.abs(cam.distort(ideal) - m).max() * cam.fx <= 1e-9
            if not (p1 or p2):
                assert np.hypot(*ideal) < fold + 1e-5


def test_camera_keyword_equals_converted_input() -> None:
    rng = np.random.default_rng(4)
    view = synthetic_view(30, rng, CAM, noise=0.0)
    image = CAM.image_coordinates(view.pixels)
    z = CAM.camera_constant
    a = resection.resect(view.pixels, view.objects, camera=CAM)
    b = resection.resect(image, view.objects, z)
    assert np.array_equal(a.rotation, b.rotation) and np.array_equal(a.centre, b.centre)
    assert np.abs(a.rotation - view.pose.rotation).max() < 1e-9
    p = resection.p3p(view.pixels[:3], view.objects[:3], camera=CAM)
    q = resection.p3p(image[:3], view.objects[:3], z)
    assert len(p) == len(q) > 0
    assert all(np.array_equal(s.rotation, t.rotation) for s, t in zip(p, q, strict=True))
    batch = resection.p3p_batch(view.pixels[None, :3], view.objects[None, :3], camera=CAM)
    assert np.array_equal(
        batch.valid, resection.p3p_batch(image[None, :3], view.objects[None, :3], z).valid
    )


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"camera": CAM, "camera_constant": 1000.0}, "^camera_constant: give either"),
        ({"camera": CAM, "principal_point": (1.0, 2.0)}, "^principal_point: given by camera"),
        ({"camera": "pinhole"}, "^camera: expected"),
        ({}, "^camera_constant: required"),
    ],
)
def test_camera_keyword_conflicts(kwargs: dict, match: str) -> None:
    view = synthetic_view(10, np.random.default_rng(0), CAM, noise=0.0)
    with pytest.raises(ValueError, match=match):
        resection.resect(view.pixels, view.objects, **kwargs)


@pytest.mark.parametrize("threshold", [None, 2.0])
def test_y_down_pixels_passed_as_eq1_coordinates_are_caught(threshold: float | None) -> None:
    # The silent case: OpenCV pixels with principal_point=(cx, cy) and ransac=True. The data
    # are the mirror image of what eq. 1 expects: RANSAC finds a reflected pose for a minority
    # of the points; the mirror image fits nearly all, and resect says so.
    cam = Camera(1000.0, 1000.0, 640.0, 480.0, y_axis="down")
    view = synthetic_view(300, np.random.default_rng(5), cam, noise=0.5, outliers=0.1)
    with pytest.raises(ValueError, match=r"^image_points: the mirror image \(y → −y\) fits"):
        resection.resect(view.pixels, view.objects, 1000.0, (640.0, 480.0), ransac=True,
                         threshold=threshold)  # fmt: skip
    good = resection.resect(view.pixels, view.objects, camera=cam, ransac=True, threshold=threshold)
    # (default threshold 1 mrad = 1 px here: it keeps ~86 % of the 270 good points at 0.5 px
    # noise per axis, 1 − exp(−2))
    assert good.converged and good.inliers.sum() >= (260 if threshold else 220)
    c = (np.trace(good.rotation.T @ view.pose.rotation) - 1) / 2
    assert np.degrees(np.arccos(min(1.0, c))) < 0.05


@pytest.mark.parametrize("focal", [1e-200, 1e-40, 1e40, 1e200])
@pytest.mark.parametrize("ransac", [False, True])
def test_camera_keyword_is_exact_in_any_pixel_unit(focal: float, ransac: bool) -> None:
    # the same normalised measurements in a pixel unit 1e±200 times another: camera= goes
    # through the same exact rescaling of the image unit as camera_constant= does
    rng = np.random.default_rng(8)
    view = synthetic_view(25, rng, CAM, noise=0.3)
    normalised = CAM.undistort((view.pixels - [CAM.cx, CAM.cy]) / [CAM.fx, CAM.fy])
    big = Camera(focal, focal, 0.0, 0.0, y_axis="down")
    threshold = None if not ransac else 2.0 * focal / CAM.fx
    ref = resection.resect(view.pixels, view.objects, camera=CAM, ransac=ransac,
                           threshold=None if not ransac else 2.0)  # fmt: skip
    got = resection.resect(normalised * focal, view.objects, camera=big, ransac=ransac,
                           threshold=threshold)  # fmt: skip
    assert got.converged
    assert np.abs(got.rotation - ref.rotation).max() < 1e-12
    assert np.linalg.norm(got.centre - ref.centre) < 1e-9 * np.linalg.norm(ref.centre)
    assert got.sigma0 == pytest.approx(ref.sigma0 * focal / CAM.fx, rel=1e-9)


@pytest.mark.parametrize("focal", [1e-320, 1e-300, 1e300])
def test_conversions_never_return_a_non_finite_number(focal: float) -> None:
    cam = Camera(focal, focal, 0.0, 0.0, k1=-0.1, y_axis="down")
    far = np.array([[1e10, 5.0], [1e300, -1e300], [3.0, 4.0]])
    for convert, name in ((cam.image_coordinates, "image_points"), (cam.measurements, "image")):
        for rows in (far[:1], far[1:2], far):
            try:
                out = convert(rows)
            except ValueError as exc:
                assert str(exc).startswith(f"{name}: ")
            else:
                assert np.isfinite(out).all()


@pytest.mark.parametrize("tol", [1, 1.5, 1e300])
def test_a_quaternion_tolerance_that_admits_zero_is_refused(tol: float) -> None:
    with pytest.raises(ValueError, match=r"^tol: must be below 1"):
        resection.Pose.from_poselib([0.0, 0.0, 0.0, 0.0], [0.0, 0.0, 0.0], tol=tol)
