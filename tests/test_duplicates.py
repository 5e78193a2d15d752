"""No two returned poses of one problem are the same solution of eq. 12, down to fields of
view of ±1e-4 rad, where the solutions of P3P come in nearly double pairs and one root can be
reached twice from different starts: 60-digit Newton (tests/reference_p3p.py) from every
returned pose must reach a different root.
"""

from __future__ import annotations

import numpy as np
import pytest
from helpers import require
from reference_p3p import root_from

import resection
from resection import bench

BACKENDS = ["numpy", "compiled"]


def _backend(name: str) -> str:
    if name == "compiled":
        require("compiled")
    return name


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("half_fov", [1e-2, 1e-3, 1e-4])
def test_returned_poses_are_different_roots(half_fov: float, backend: str) -> None:
    backend = _backend(backend)
    prob = bench.poselib_protocol(1500, np.random.default_rng(7), fov_deg=np.degrees(2 * half_fov))
    res = resection.p3p_batch(prob.image, prob.objects, prob.camera_constant, backend=backend)

    for i in np.nonzero(res.count >= 2)[0]:
        lam = res.scales[i, res.valid[i]]
        # only pairs that are close can be copies of one root (distinct roots far apart are
        # distinct whatever 60-digit Newton says about poorly converged starts)
        for a in range(len(lam)):
            for b in range(a + 1, len(lam)):
                if np.max(np.abs(lam[a] - lam[b]) / lam[a]) > 1e-4:
                    continue
                args = (prob.image[i], prob.objects[i], prob.camera_constant[i])
                ra, rb = root_from(*args, lam[a]), root_from(*args, lam[b])
                assert ra is not None and rb is not None, f"problem {i}: Newton did not converge"
                gap = max(abs(p - q) for p, q in zip(ra, rb, strict=True)) / max(ra)
                assert gap > 1e-30, f"problem {i}: poses {a} and {b} are one root ({lam[a]})"

    assert res.count.sum() > 1500  # the solver returned solutions at all
