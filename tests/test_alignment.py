"""The solver's rotation route: eq. 6 aligned (derivations.alignment) and its generated kernels."""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp
from helpers import BACKWARD_CASES, HALF_TURNS, reprojection_angles, require, rotated_problem

import resection
from derivations import alignment
from derivations import symbols as s
from resection import P3POptions, solver
from resection._generated import kernels as k
from resection.bench import PROTOCOLS, matched_errors, poselib_protocol
from resection.rotations import axis_angle_to_matrix

#: The paper's route (eqs. 13–15), and the same without the 180° remedy and the triad rescue.
CAYLEY = P3POptions(rotation="cayley")
PLAIN_CAYLEY = P3POptions(rotation="cayley", half_turn_remedy=False, backward_tolerance=np.inf)


def test_dual_basis_inverts_the_object_frame() -> None:
    assert alignment.dual_basis_check()


def test_rotations_preserve_cross_products() -> None:
    assert alignment.cross_product_check()


@pytest.mark.slow
def test_alignment_reproduces_the_model_exactly() -> None:
    assert alignment.model_check(samples=6, seed=3)


@pytest.mark.slow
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


@pytest.mark.slow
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


def test_cayley_route_agrees_with_alignment() -> None:
    """The paper's eqs. 13–15 (``P3POptions(rotation="cayley")``) and the alignment give the
    same poses on the same λ: same solution sets, rotations and centres to rounding."""
    prob = poselib_protocol(400, np.random.default_rng(5))
    aligned = resection.p3p_batch(prob.image, prob.objects, 1.0, backend="numpy")
    paper = resection.p3p_batch(prob.image, prob.objects, 1.0, options=CAYLEY)
    assert np.array_equal(aligned.valid, paper.valid)
    assert aligned.valid.sum() >= 600  # about 1.7 solutions per problem
    v = aligned.valid
    assert np.abs(aligned.rotation[v] - paper.rotation[v]).max() < 1e-10
    size = np.abs(prob.objects).max()
    assert np.abs(aligned.centre[v] - paper.centre[v]).max() < 1e-10 * size
    # and both find the ground truth of every problem
    assert not np.isnan(matched_errors(aligned, prob)).any()
    assert not np.isnan(matched_errors(paper, prob)).any()


def _reprojection_angles(image, objects, options: P3POptions) -> list[float]:
    poses = resection.p3p(image, objects, 1.0, backend="numpy", options=options)
    return [float(reprojection_angles(q.rotation, q.centre, image, objects).max()) for q in poses]


#: Third object point 1e-5 … 1e-8 off the line of the first two (found by a seeded search: with
#: the orthogonality trigger at ∞ a returned pose reprojects at 1.6e-5 rad).
NEAR_COLLINEAR = (
    [
        [-0.37571672350043606, 0.17062441469363032],
        [0.1471895115742501, 0.11538511148125385],
        [-0.19985877941859878, 0.1520470065376508],
    ],
    [
        [-2.269194469295572, 0.40651897143688365, -4.337976940722727],
        [0.19118502221773498, 0.2196843580089228, -3.2260884836233923],
        [-1.2850426659575793, 0.33178535756541916, -3.893221533881269],
    ],
)


def test_near_collinear_points_need_the_triad(monkeypatch: pytest.MonkeyPatch) -> None:
    """Near-collinear object points (numpy backend, alignment route): with the triad of eq. 6
    behind it, every returned pose reprojects; without it (the solver's orthogonality trigger
    at ∞, a constant of the solver, not an option) the aligned R of some candidates is off
    orthogonality by ~1e-8 and poses that do not reproject come out."""
    image, objects = (np.array(a) for a in NEAR_COLLINEAR)
    angles = _reprojection_angles(image, objects, P3POptions())
    assert angles and max(angles) <= 1e-9
    monkeypatch.setattr(solver, "ORTHOGONALITY_TOLERANCE", np.inf)
    assert max(_reprojection_angles(image, objects, P3POptions())) > 1e-9


def test_near_collinear_points_cayley_route_needs_the_triad() -> None:
    """The same points on the Cayley route: with the triad every pose reprojects; without it
    (``backward_tolerance`` = ∞) the route's backward-error gate rejects every pose."""
    image, objects = (np.array(a) for a in BACKWARD_CASES["near_collinear"])
    angles = _reprojection_angles(image, objects, CAYLEY)
    assert angles and max(angles) <= 1e-9
    plain = P3POptions(rotation="cayley", backward_tolerance=np.inf)
    assert _reprojection_angles(image, objects, plain) == []


@pytest.mark.parametrize("backend", ["compiled", "numpy"])
def test_near_camera_points_are_reproduced(backend: str) -> None:
    """One object point 10⁻² to 10⁻⁶·⁵ as far from the camera as the others: every returned
    pose reproduces the object points through eq. 1 (with its own λ) to 1e-12 of the object's
    size — the bound the orthogonality test gives the aligned rotation."""
    if backend == "compiled" and not resection.compiled.available():
        require("compiled")
    rng = np.random.default_rng(1)
    for _ in range(150):
        ax = rng.normal(size=3)
        rot = axis_angle_to_matrix(ax / np.linalg.norm(ax), rng.uniform(0, np.pi))
        image = rng.uniform(-1, 1, (3, 2))
        lam = np.array([10 ** -rng.uniform(2, 6.5), rng.uniform(1, 3), rng.uniform(1, 3)])
        v = np.column_stack([image, -np.ones(3)])
        centre = rng.normal(size=3) * 3
        objects = centre + lam[:, None] * v @ rot.T
        size = np.abs(objects - objects.mean(axis=0)).max()
        poses = resection.p3p(image, objects, 1.0, backend=backend)
        for q in poses:
            model = q.centre + np.array(q.scales)[:, None] * (v @ q.rotation.T)
            assert np.abs(model - objects).max() <= 1e-12 * size
            assert np.abs(q.rotation @ q.rotation.T - np.eye(3)).max() < 1e-14
        # and each problem's true pose is among them
        err = [max(np.abs(q.rotation - rot).max(), np.abs(q.centre - centre).max()) for q in poses]
        assert poses and min(err) < 1e-8


def test_accepting_on_the_step_alone_changes_nothing(monkeypatch: pytest.MonkeyPatch) -> None:
    """A candidate away from a double root whose Newton step is below ACCEPT_STEP_TOLERANCE is
    taken without a residual test (most candidates are: counted); with the residual test
    always (tolerance −1: not even a zero step is accepted) the solutions are the same (numpy
    backend, both protocols)."""
    real, taken = solver._negligible, []

    def spy(step, lams, tol=solver.STEP_TOLERANCE):
        out = real(step, lams, tol)
        if tol == solver.ACCEPT_STEP_TOLERANCE:
            taken.append(int(out.sum()))
        return out

    monkeypatch.setattr(solver, "_negligible", spy)
    for protocol in ("poselib", "aerial"):
        prob = PROTOCOLS[protocol](2000, np.random.default_rng(8))
        args = (prob.image, prob.objects, prob.camera_constant)
        taken.clear()
        fast = resection.p3p_batch(*args, backend="numpy")
        assert sum(taken) > 2000  # the fast path is the common one
        with monkeypatch.context() as m:
            m.setattr(solver, "ACCEPT_STEP_TOLERANCE", -1.0)
            slow = resection.p3p_batch(*args, backend="numpy")
        assert np.array_equal(fast.valid, slow.valid)
        assert np.abs(fast.rotation - slow.rotation).max() < 1e-9


def test_unknown_rotation_route_is_refused() -> None:
    with pytest.raises(ValueError, match=r"^rotation: 'cayly' is not one of"):
        P3POptions(rotation="cayly")


@pytest.mark.parametrize("axis", list(HALF_TURNS))
def test_cayley_route_exact_half_turn(axis: str) -> None:
    """The paper's route at an exact half turn (numpy backend): with the sign-matrix remedy every
    half turn is recovered to rounding; without the remedy and the triad rescue the half turn
    about (1, 1, 1) is lost, about the coordinate axes the plain route still works, and about
    (1, 1, 0) rounding decides (the solve of the singular normal equations may land on a huge
    multiple of the axis, whose Cayley rotation is the half turn): no assertion there."""
    r = HALF_TURNS[axis]
    image, objects, centre = rotated_problem(r)

    def error(options: P3POptions) -> float:
        got = resection.p3p(image, objects, 1.0, options=options)
        err = [max(np.abs(q.rotation - r).max(), np.abs(q.centre - centre).max() / 5) for q in got]
        return min(err, default=np.inf)

    assert error(CAYLEY) < 1e-13, axis
    if axis == "xyz":
        assert not error(PLAIN_CAYLEY) < 1e-6, axis
    elif axis != "xy":
        assert error(PLAIN_CAYLEY) < 1e-13, axis
