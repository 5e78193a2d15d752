"""The solver's rotation route: eq. 6 aligned (derivations.alignment) and its generated kernels."""

from __future__ import annotations

import sys

import numpy as np
import pytest
import sympy as sp
from helpers import BACKWARD_CASES

import resection
from derivations import alignment
from derivations import symbols as s
from resection._generated import kernels as k
from resection.bench import matched_errors, poselib_protocol
from resection.rotations import axis_angle_to_matrix


def test_dual_basis_inverts_the_object_frame() -> None:
    assert alignment.dual_basis_check()


def test_rotations_preserve_cross_products() -> None:
    assert alignment.cross_product_check()


def test_alignment_reproduces_the_model_exactly() -> None:
    assert alignment.model_check(samples=6, seed=3)


def test_model_check_rejects_a_wrong_formula(monkeypatch: pytest.MonkeyPatch) -> None:
    # R = sum_k d_k m_k^T (the transpose: Rᵀ in place of R) must fail the exact check
    wrong = alignment.rotation().T
    monkeypatch.setattr(alignment, "rotation", lambda: wrong)
    assert not alignment.model_check(samples=2)


def test_dual_basis_is_factored() -> None:
    # rows (D2 × n, n × D1, n)/|n|², n = D1 × D2, as built: not the expanded |D1 × D2|²,
    # which cancels for a sliver triangle
    d1, d2 = alignment.object_sides()
    n = d1.cross(d2)
    expected = sp.Matrix.vstack(*(r.T / n.dot(n) for r in (d2.cross(n), n.cross(d1), n)))
    assert alignment.dual_basis() == expected


@pytest.mark.parametrize("seed", range(5))
def test_generated_kernels_return_the_rotation_and_centre(seed: int) -> None:
    rng = np.random.default_rng(seed)
    axis = rng.normal(size=3)
    rot = axis_angle_to_matrix(axis / np.linalg.norm(axis), rng.uniform(0, np.pi))
    centre = rng.normal(size=3)
    image = rng.uniform(-0.5, 0.5, size=(3, 2))
    lam = rng.uniform(1.0, 5.0, size=3)
    v = np.column_stack([image, -np.ones(3)])
    objects = centre + lam[:, None] * v @ rot.T  # eq. 1, z = 1
    d1, d2 = objects[0] - objects[1], objects[2] - objects[0]
    dual = k.object_dual_basis(*d1, *d2)
    data = [*image.ravel(), 1.0]
    r = np.array(k.alignment(*dual, *lam, *data)).reshape(3, 3)
    assert np.abs(r - rot).max() < 1e-13
    x0 = np.array(k.mean_centre(*rot.ravel(), *objects.mean(axis=0), *lam, *data))
    assert np.abs(x0 - centre).max() < 1e-13


def test_kernel_inputs_are_the_derivation_symbols() -> None:
    from derivations import codegen

    kern = {kk.name: kk for kk in codegen.kernels()}
    assert kern["object_dual_basis"].inputs[:3] == (
        s.Xd[(1, 2)],
        s.Yd[(1, 2)],
        s.Zd[(1, 2)],
    )
    assert kern["object_dual_basis"].inputs[3:] == (s.Xd[(3, 1)], s.Yd[(3, 1)], s.Zd[(3, 1)])
    names = [name for name, _ in kern["alignment"].outputs]
    assert names == [f"r{m}{n}" for m in (1, 2, 3) for n in (1, 2, 3)]
    assert not kern["normal_equations"].in_c and kern["alignment"].in_c


def test_cayley_route_agrees_with_alignment(monkeypatch: pytest.MonkeyPatch) -> None:
    """The paper's eqs. 13–15 (numpy ROTATION = "cayley") and the alignment give the same
    poses on the same λ: same solution sets, rotations and centres to rounding."""
    prob = poselib_protocol(400, np.random.default_rng(5))
    module = sys.modules["resection.p3p"]
    aligned = resection.p3p_batch(prob.image, prob.objects, 1.0, backend="numpy")
    monkeypatch.setattr(module, "ROTATION", "cayley")
    paper = resection.p3p_batch(prob.image, prob.objects, 1.0, backend="numpy")
    assert np.array_equal(aligned.valid, paper.valid)
    assert aligned.valid.sum() >= 600  # about 1.7 solutions per problem
    v = aligned.valid
    assert np.abs(aligned.rotation[v] - paper.rotation[v]).max() < 1e-10
    size = np.abs(prob.objects).max()
    assert np.abs(aligned.centre[v] - paper.centre[v]).max() < 1e-10 * size
    # and both find the ground truth of every problem
    assert not np.isnan(matched_errors(aligned, prob)).any()
    assert not np.isnan(matched_errors(paper, prob)).any()


def test_orthogonality_fallback_keeps_poses_reprojecting(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """Near-collinear object points: the aligned R of some candidates is off orthogonality
    by ~1e-8 and their poses do not reproject; the triad fallback with its backward-error
    gate returns only poses that do (without it, bad poses come out)."""
    image, objects = (np.array(a) for a in BACKWARD_CASES["near_collinear"])
    v = np.column_stack([image, -np.ones(3)])

    def worst_angle() -> float:
        poses = resection.p3p(image, objects, 1.0, backend="numpy")
        assert poses
        worst = 0.0
        for q in poses:
            u = (objects - q.centre) @ q.rotation
            ang = np.arctan2(np.linalg.norm(np.cross(u, v), axis=1), np.sum(u * v, axis=1))
            worst = max(worst, float(ang.max()))
        return worst

    assert worst_angle() <= 1e-9
    monkeypatch.setattr(sys.modules["resection.p3p"], "ORTHOGONALITY_TOLERANCE", np.inf)
    assert worst_angle() > 1e-9
