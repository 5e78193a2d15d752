"""P3P returns the same solution set for every order of the three points, and misses no
solution that the data determine — on configurations where that is hard: two object points
close together (relative to the third), a far third point, near-collinear object points,
flat terrain in map coordinates. Reference: tests/reference_p3p.py (60-digit mpmath roots of
Grunert's quartic, no linear back-substitution).

A reference solution must be found when it is *determined by the data*: its pose's condition
(1/σ_min of the image-tangent Jacobian, computed here independently of the solver, see
:func:`condition`) times the input's resolution is at most 1e-9. Matching: λ within 1e-6
relative.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from helpers import examples, require
from hypothesis import HealthCheck, Phase, given, settings
from hypothesis import strategies as st
from reference_p3p import solutions

import resection
from resection import rotations

EPS = np.finfo(float).eps
ORDERS = [list(p) for p in itertools.permutations(range(3))]
BACKENDS = ["numpy", "compiled"]
MATCH = 1e-6
DETERMINED = 1e-9

SETTINGS = settings(
    deadline=None,
    max_examples=examples(25),
    derandomize=True,
    database=None,
    phases=(Phase.explicit, Phase.generate),
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much],
)


def _pose(lam: np.ndarray, image: np.ndarray, objects: np.ndarray, z: float):
    """R, X0 from λ (the camera-frame points λ_i v_i fitted to the object points, SVD)."""
    cam = lam[:, None] * np.column_stack([image, np.full(3, -z)])
    a, b = cam - cam.mean(0), objects - objects.mean(0)
    u, _, vt = np.linalg.svd(b.T @ a)
    r = u @ np.diag([1.0, 1.0, np.sign(np.linalg.det(u @ vt))]) @ vt
    return r, objects.mean(0) - r @ cam.mean(0)


def condition(lam: np.ndarray, image: np.ndarray, objects: np.ndarray, z: float) -> float:
    """1/σ_min of the Jacobian of the six image tangents with respect to a rotation increment
    and the centre increment in units of the mean range (as ``Pose.condition`` is defined),
    built here from skew matrices."""
    r, centre = _pose(lam, image, objects, z)
    u = (objects - centre) @ r
    d = float(np.mean(np.linalg.norm(u, axis=1)))
    rows = []
    for ui in u:
        w = -ui[2]
        tangent = np.array([[1 / w, 0, ui[0] / w**2], [0, 1 / w, ui[1] / w**2]])
        rows.append(tangent @ np.hstack([rotations.skew(ui).T, -d * np.eye(3)]))
    smallest = float(np.linalg.svd(np.vstack(rows), compute_uv=False)[-1])
    return 1.0 / smallest if smallest > 0 else np.inf


def resolution(lam: np.ndarray, image: np.ndarray, objects: np.ndarray, z: float) -> float:
    """The input's relative resolution: float64 spacing of the object coordinates over the
    shortest ray, and of the image tangents."""
    _, centre = _pose(lam, image, objects, z)
    shortest = float(np.linalg.norm(objects - centre, axis=1).min())
    big = float(max(np.abs(objects).max(), np.abs(centre).max()))
    return 4 * EPS * (1.0 + big / shortest + float(np.abs(image / z).max()))


def solved(image, objects, z, backend: str) -> list[list[np.ndarray]]:
    """λ of every returned pose (in the caller's point order), for each of the six orders."""
    out = []
    for order in ORDERS:
        poses = resection.p3p(image[order], objects[order], z, backend=backend)
        back = np.argsort(order)
        out.append([np.asarray(p.scales)[back] for p in poses])
    return out


def _same(a: np.ndarray, b: np.ndarray) -> bool:
    return bool(np.max(np.abs(a - b) / b) <= MATCH)


def check(image: np.ndarray, objects: np.ndarray, z: float, backend: str) -> None:
    sets = solved(image, objects, z, backend)
    first = sets[0]
    for order, got in zip(ORDERS, sets, strict=True):
        assert len(got) == len(first), f"order {order}: {len(got)} poses, order 012: {len(first)}"
        for lam in got:
            assert any(_same(lam, other) for other in first), f"order {order}: {lam} extra"
    for lam in solutions(image, objects, z):
        if condition(lam, image, objects, z) * resolution(lam, image, objects, z) > DETERMINED:
            continue
        for order, got in zip(ORDERS, sets, strict=True):
            assert any(_same(g, lam) for g in got), f"order {order}: missed {lam}"


@st.composite
def clustered(draw, kind: str):
    """A camera at X0 looking along −z of a random rotation; image half-angle up to 0.6 rad."""
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    z = float(10 ** rng.uniform(-1.5, 3.5))
    q = rng.normal(size=4)
    r = rotations.quaternion_to_matrix(q / np.linalg.norm(q))
    half = rng.uniform(0.05, 0.6)
    xy = rng.uniform(-half, half, (3, 2))
    depth = rng.uniform(1.0, 10.0, 3)
    offset = rng.normal(size=3) * 10
    if kind == "close":  # points 1 and 3 within 1e-5 … 1e-1 of each other (relative)
        sep = 10 ** rng.uniform(-5, -1)
        xy[2] = xy[0] + sep * half * rng.normal(size=2)
        depth[2] = depth[0] * (1 + sep * rng.normal())
    elif kind == "far":  # the third point 10 … 10⁴ times as far as the first
        depth[2] = depth[0] * 10 ** rng.uniform(1, 4)
    elif kind == "near_collinear":  # third object point 1e-2 … 1e-6 off the line 1–2
        u = np.column_stack([xy, -np.ones(3)]) * depth[:, None]
        t, off = rng.uniform(0.2, 0.8), 10 ** rng.uniform(-6, -2)
        normal = np.cross(u[1] - u[0], rng.normal(size=3))
        u[2] = (
            u[0]
            + t * (u[1] - u[0])
            + off * np.linalg.norm(u[1] - u[0]) * normal / (np.linalg.norm(normal))
        )
        xy, depth = -u[:, :2] / u[:, 2:], -u[:, 2]
    elif kind == "flat_map":  # near-nadir view of flat terrain at map offsets, two points close
        r = rotations.opk_to_matrix(rng.normal(scale=0.05, size=3))
        depth = np.full(3, 1500.0)
        xy[2] = xy[0] + 10 ** rng.uniform(-4, -2) * rng.normal(size=2)
        offset = np.array([5e5, 5e6, 0.0]) + rng.uniform(-1e3, 1e3, 3)
    u = np.column_stack([xy, -np.ones(3)]) * depth[:, None]
    objects = offset + u @ r.T
    if kind == "flat_map":
        objects[:, 2] = np.round(objects[:, 2], 3)  # terrain heights as a survey gives them
        objects = np.round(objects, 3)
    return xy * z, objects, z


#: The aerial triple whose solution set depended on the point order (image in pixels, y up;
#: camera constant 30975 px; object E, N, h in metres): four solutions in every order.
AERIAL = (
    np.array([[12518.63, -5106.71], [4477.09, -8365.0], [12098.62, -5625.61]]),
    np.array(
        [
            [816984.471, 6284455.691, 50.829],
            [816527.755, 6284267.148, 51.727],
            [816960.761, 6284425.977, 50.895],
        ]
    ),
    30975.0,
)


def _backend(name: str) -> str:
    if name == "compiled":
        require("compiled")
    return name


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.slow
def test_aerial_triple_has_four_solutions_in_every_order(backend: str) -> None:
    sets = solved(*AERIAL, _backend(backend))
    assert [len(s) for s in sets] == [4] * 6
    check(*AERIAL, backend)


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("kind", ["close", "far", "near_collinear", "flat_map"])
@pytest.mark.slow
def test_same_solutions_in_every_order_and_none_missed(kind: str, backend: str) -> None:
    backend = _backend(backend)

    @SETTINGS
    @given(clustered(kind))
    def run(problem) -> None:
        image, objects, z = problem
        try:
            resection.p3p(image, objects, z)
        except ValueError:  # refused (e.g. collinear to rounding): every order must refuse
            for order in ORDERS:
                with pytest.raises(ValueError):
                    resection.p3p(image[order], objects[order], z, backend=backend)
            return
        check(image, objects, z, backend)

    run()
