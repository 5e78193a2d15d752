"""The compiled and the numpy backend return the same solution set wherever the problem
determines it: every pose one backend returns whose condition × input resolution is at most
1e-9 is returned by the other too (λ within 1e-6). Differential property test over clustered
depths (one or two points 10⁻² … 10⁻⁶ as far from the camera as the others) at map-sized
offsets, and over the clustered configurations of tests/test_point_order.py.
"""

from __future__ import annotations

import numpy as np
import pytest
from helpers import examples, require
from hypothesis import given, settings
from hypothesis import strategies as st
from test_point_order import DETERMINED, ORDERS, SETTINGS, _same, clustered, condition, resolution

import resection
from resection import rotations


@st.composite
def clustered_depths(draw):
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    q = rng.normal(size=4)
    r = rotations.quaternion_to_matrix(q / np.linalg.norm(q))
    xy = rng.uniform(-0.5, 0.5, (3, 2))
    depth = rng.uniform(1.0, 40.0, 3)
    near = rng.permutation(3)[: draw(st.integers(1, 2))]
    depth[near] *= 10 ** rng.uniform(-6, -2, near.size)
    offset = np.array([2.0**18, -(2.0**18), 2.0**17]) + rng.normal(size=3)
    objects = offset + (np.column_stack([xy, -np.ones(3)]) * depth[:, None]) @ r.T
    return xy, objects, 1.0


def _determined(poses, image, objects, z) -> list[np.ndarray]:
    out = []
    for p in poses:
        lam = np.asarray(p.scales)
        if condition(lam, image, objects, z) * resolution(lam, image, objects, z) <= DETERMINED:
            out.append(lam)
    return out


def _agree(problem) -> None:
    for order in ORDERS:
        _agree_in_order(*(np.asarray(a)[order] for a in problem[:2]), problem[2])


def _agree_in_order(image, objects, z) -> None:
    try:
        a = resection.p3p(image, objects, z, backend="numpy")
    except ValueError:
        with pytest.raises(ValueError):
            resection.p3p(image, objects, z, backend="compiled")
        return
    b = resection.p3p(image, objects, z, backend="compiled")
    for mine, theirs, name in ((a, b, "numpy"), (b, a, "compiled")):
        for lam in _determined(mine, image, objects, z):
            assert any(_same(np.asarray(t.scales), lam) for t in theirs), (
                f"{name} returns {lam}, the other backend does not"
            )


@pytest.fixture(autouse=True)
def _compiled() -> None:
    require("compiled")


@settings(SETTINGS, max_examples=examples(150))
@given(clustered_depths())
@pytest.mark.slow
def test_backends_agree_on_clustered_depths_at_map_offsets(problem) -> None:
    _agree(problem)


@pytest.mark.parametrize("kind", ["close", "far", "flat_map"])
@pytest.mark.slow
def test_backends_agree_on_clustered_configurations(kind: str) -> None:
    @settings(SETTINGS, max_examples=examples(40))
    @given(clustered(kind))
    def run(problem) -> None:
        _agree(problem)

    run()
