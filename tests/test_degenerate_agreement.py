"""``p3p`` and ``p3p_batch`` agree on every degenerate input class: a problem ``p3p`` refuses
with a ``ValueError`` has no valid solution in ``p3p_batch`` (both backends), and a problem
``p3p_batch`` solves is solved by ``p3p`` with the same solutions. The classes are those of
the table in notebooks/limits.md."""

from __future__ import annotations

import numpy as np
import pytest
from helpers import require

import resection

IMAGE = np.array([[0.1, 0.2], [-0.2, 0.15], [0.05, -0.25]])
OBJECTS = np.array([[1.0, 2.0, -5.0], [-1.5, 1.8, -6.0], [0.4, -2.1, -5.5]])


def _case(kind: str) -> tuple[np.ndarray, np.ndarray]:
    image, objects = IMAGE.copy(), OBJECTS.copy()
    if kind == "coincident image points":  # two keypoints at one pixel, two 3-D points
        image[1] = image[0]
    elif kind == "coincident object points":
        objects[2] = objects[0]
    elif kind == "collinear object points":
        objects[2] = objects[0] + 0.4 * (objects[1] - objects[0])
    elif kind == "parallel rays":  # 1e-17 apart: one ray in float64
        image[2] = image[0] * (1 + 1e-17)
    elif kind == "nearly coincident image points":  # distinct: must be solved, not refused
        image[1] = image[0] + 1e-6
    return image, objects


KINDS = [
    "coincident image points",
    "coincident object points",
    "collinear object points",
    "parallel rays",
    "nearly coincident image points",
]


@pytest.mark.parametrize("backend", ["numpy", "compiled"])
@pytest.mark.parametrize("kind", KINDS)
def test_p3p_and_p3p_batch_agree(kind: str, backend: str) -> None:
    if backend == "compiled":
        require("compiled")
    image, objects = _case(kind)
    batch = resection.p3p_batch(image[None], objects[None], 1.0, backend=backend)
    try:
        poses = resection.p3p(image, objects, 1.0, backend=backend)
    except ValueError:
        assert batch.count[0] == 0, f"{kind}: p3p refuses, p3p_batch returns {batch.count[0]}"
        assert not np.any(batch.rotation[0]) and not np.any(batch.centre[0])
        return
    assert kind == "nearly coincident image points", f"{kind}: p3p did not refuse"
    assert batch.count[0] == len(poses)
    for j, pose in enumerate(poses):
        np.testing.assert_array_equal(batch.rotation[0, j], pose.rotation)


def test_degenerate_problems_in_a_batch_leave_the_others_alone() -> None:
    cases = [_case(k) for k in KINDS]
    images = np.array([c[0] for c in cases] + [IMAGE])
    objects = np.array([c[1] for c in cases] + [OBJECTS])
    batch = resection.p3p_batch(images, objects, 1.0)
    assert list(batch.count[:4]) == [0, 0, 0, 0]
    assert batch.count[4] > 0 and batch.count[5] > 0
