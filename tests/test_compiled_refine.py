"""The compiled refinement ``resection._refine_c`` (setup.py) and its loader
``resection.compiled_refine``: the same Gauss–Newton rule and statistics as the numpy
reference (``resect.refine(..., backend="numpy")``, ``classical.precision``) on random views
of 6–2,000 points, noisy and exact, near the origin and at map coordinates; the numpy
fallback where the extension is missing or stale; bad input still refused by name.
"""

from __future__ import annotations

import importlib
import sys
import warnings

import numpy as np
import pytest

from resection import _validation, compiled_refine, resect, rotations
from resection.bench_resect import CAMERA, synthetic_view
from resection.camera import solver_input

resect_module = importlib.import_module("resection.n_point")

needs_backend = pytest.mark.needs("compiler")

#: (points, noise px, object-frame offset) of the compared views.
CASES = [
    (n, noise, offset)
    for n in (6, 25, 200, 2000)
    for noise in (0.0, 0.5)
    for offset in (None, (4.5e5, 5.3e6, 300.0))
]


def _problem(n: int, noise: float, offset, seed: int):
    """Reduced image, objects, z of a synthetic view and a start near its true pose."""
    rng = np.random.default_rng(seed)
    view = synthetic_view(n, rng, noise=noise, offset=None if offset is None else np.array(offset))
    image, z, pp = solver_input(CAMERA, view.pixels, None, (0.0, 0.0))
    image = np.asarray(image) - pp
    turn = rotations.opk_to_matrix(rng.normal(scale=0.02, size=3))
    start = (view.pose.rotation @ turn, view.pose.centre + rng.normal(scale=0.05, size=3))
    return image, view.objects, z, start


@pytest.fixture
def fresh_loader(monkeypatch: pytest.MonkeyPatch):
    """The loader's cached state discarded for the test, restored afterwards."""
    monkeypatch.setattr(compiled_refine.EXTENSION, "_verdict", None)
    return monkeypatch


@needs_backend
def test_extension_is_built_from_the_current_header() -> None:
    assert compiled_refine.available(), compiled_refine.reason()
    assert compiled_refine.reason() == ""


@needs_backend
@pytest.mark.parametrize(("n", "noise", "offset"), CASES)
@pytest.mark.parametrize("seed", range(3))
def test_refine_agrees_with_numpy(n: int, noise: float, offset, seed: int) -> None:
    image, objects, z, (r0, c0) = _problem(n, noise, offset, seed)
    ref = resect_module.refine(r0, c0, image, objects, z, backend="numpy")
    got = resect_module.refine(r0, c0, image, objects, z)
    assert got[2:] == ref[2:]  # iterations, converged
    assert ref[3]
    assert np.abs(got[0] - ref[0]).max() < 1e-10
    spread = resect_module.object_spread(objects)
    assert np.linalg.norm(got[1] - ref[1]) < 1e-10 * max(spread, np.linalg.norm(ref[1]) * 1e-6)


@needs_backend
@pytest.mark.parametrize("max_iterations", [1, 2])
def test_iteration_cap_agrees_with_numpy(max_iterations: int) -> None:
    image, objects, z, (r0, c0) = _problem(200, 0.5, None, 7)
    ref = resect_module.refine(r0, c0, image, objects, z, max_iterations, backend="numpy")
    got = resect_module.refine(r0, c0, image, objects, z, max_iterations)
    assert got[2:] == ref[2:] == (max_iterations, False)
    assert np.abs(got[0] - ref[0]).max() < 1e-12


@needs_backend
@pytest.mark.parametrize(("n", "noise", "offset"), CASES)
def test_resect_statistics_agree_with_numpy(n: int, noise: float, offset) -> None:
    view = synthetic_view(
        n,
        np.random.default_rng(n),
        noise=noise,
        offset=None if offset is None else np.array(offset),
    )
    ref = resect(view.pixels, view.objects, camera=CAMERA, backend="numpy")
    got = resect(view.pixels, view.objects, camera=CAMERA)
    assert (got.iterations, got.converged) == (ref.iterations, ref.converged)
    assert np.abs(got.rotation - ref.rotation).max() < 1e-10
    assert np.abs(got.residuals - ref.residuals).max() < 1e-9  # pixels
    assert np.allclose(got.scales, ref.scales, rtol=1e-10, atol=0)
    if noise:
        assert got.sigma0 == pytest.approx(ref.sigma0, rel=1e-8)
        assert np.abs(got.covariance - ref.covariance).max() < 1e-7 * np.abs(ref.covariance).max()
    else:  # σ0 at the rounding level of the data (1e-8 px at map coordinates): equal as
        # such; the cofactor matrices agree
        assert got.sigma0 < 1e-7 and ref.sigma0 < 1e-7
        q_got, q_ref = got.covariance / got.sigma0**2, ref.covariance / ref.sigma0**2
        assert np.abs(q_got - q_ref).max() < 1e-7 * np.abs(q_ref).max()


def test_without_the_extension_resect_is_the_numpy_path(fresh_loader) -> None:
    view = synthetic_view(50, np.random.default_rng(3))
    ref = resect(view.pixels, view.objects, camera=CAMERA, backend="numpy")
    fresh_loader.setitem(sys.modules, "resection._refine_c", None)  # import fails
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert not compiled_refine.available()
    assert "not built" in compiled_refine.reason()
    got = resect_module.refine(ref.rotation, ref.centre, *_reduced(view), max_iterations=3)
    numpy = resect_module.refine(
        ref.rotation, ref.centre, *_reduced(view), max_iterations=3, backend="numpy"
    )
    assert np.array_equal(got[0], numpy[0]) and got[2:] == numpy[2:]


def _reduced(view):
    image, z, pp = solver_input(CAMERA, view.pixels, None, (0.0, 0.0))
    return np.asarray(image) - pp, view.objects, z


@needs_backend
def test_stale_build_is_refused_with_one_warning(fresh_loader, tmp_path) -> None:
    other = tmp_path / "resection_collinearity.h"
    other.write_text("/* another header */\n")
    fresh_loader.setattr(compiled_refine.EXTENSION, "source", other)
    with pytest.warns(RuntimeWarning, match=r"stale build.*re-run `pip install -e \.`"):
        assert not compiled_refine.available()
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # once: no second warning
        assert not compiled_refine.available()


@pytest.mark.parametrize("bad", [np.nan, np.inf])
@pytest.mark.parametrize("name", ["image_points", "object_points"])
def test_non_finite_input_names_the_argument(bad: float, name: str) -> None:
    view = synthetic_view(30, np.random.default_rng(1))
    pixels, objects = view.pixels.copy(), view.objects.copy()
    (pixels if name == "image_points" else objects)[4, 1] = bad
    with pytest.raises(ValueError, match=name):
        resect(pixels, objects, camera=CAMERA)


@needs_backend
def test_extension_checks_buffer_sizes() -> None:
    ext = importlib.import_module("resection._refine_c")
    image, objects = np.zeros((5, 2)), np.zeros((5, 3))
    r, c, work = np.eye(3), np.zeros(3), np.empty(4 * 5)
    with pytest.raises(ValueError, match="objects"):
        ext.refine(image, objects[:4], 1.0, r, c, work, 5, 3, 1.0, 1e-9, 1e-9, 4)
    with pytest.raises(ValueError, match="work"):
        ext.refine(image, objects, 1.0, r, c, work[:3], 5, 3, 1.0, 1e-9, 1e-9, 4)


@needs_backend
@pytest.mark.parametrize("offset", [None, (4.5e5, 5.3e6, 300.0)])
def test_candidate_errors_agree_with_numpy(offset) -> None:
    view = synthetic_view(
        300, np.random.default_rng(5), offset=None if offset is None else np.array(offset)
    )
    image, objects, z = _reduced(view)
    rng = np.random.default_rng(6)
    turns = [rotations.opk_to_matrix(rng.normal(scale=s, size=3)) for s in (0.0, 0.01, 0.1, 3.0)]
    rots = np.stack([view.pose.rotation @ t for t in turns])
    cens = view.pose.centre + rng.normal(scale=0.1, size=(4, 3))
    ref = resect_module._rms_errors(rots, cens, image, objects, z, backend="numpy")
    got = resect_module._rms_errors(rots, cens, image, objects, z)
    assert np.array_equal(np.isinf(got), np.isinf(ref)) and np.isinf(ref).any()
    finite = np.isfinite(ref)
    # (numpy forms X R − X0 R, which cancels at map coordinates; C forms (X − X0) R)
    rtol = 1e-12 if offset is None else 1e-7
    assert np.allclose(got[finite], ref[finite], rtol=rtol, atol=0)


@needs_backend
@pytest.mark.parametrize("seed", range(4))
def test_spread_bounds_are_the_numpy_ones_bit_for_bit(seed: int) -> None:
    # extreme scales, coincident points and rays, non-finite entries: the same operations
    rng = np.random.default_rng(seed)
    for trial in range(150):
        count, n = int(rng.integers(1, 4)), int(rng.choice([3, 4, 7, 50]))
        e = rng.choice([-310, -300, -150, 0, 150, 300, 307], size=3)
        image = rng.normal(size=(count, n, 2)) * 10.0 ** e[0]
        objects = rng.normal(size=(count, n, 3)) * 10.0 ** e[1]
        if trial % 5 == 0:
            image[:, 0] = image[:, 1]
        if trial % 7 == 0:
            objects[:, 0] = objects[:, 1]
        if trial % 11 == 0:
            image[:, 2, 0] = np.inf
        if trial % 13 == 0:
            objects[:, 1, 2] = np.nan
        z = np.abs(rng.normal(size=count)) * 10.0 ** e[2]
        with np.errstate(all="ignore"):
            t = image / z[:, None, None]
            ray = [t[..., 0], t[..., 1], np.full(t.shape[:-1], -1.0)]
            length = _validation._norm_of(ray)
            unit = [c / length for c in ray]
            pick = np.unique(rng.integers(0, n, size=4))
            ref = _validation._sine_bounds(unit, objects, pick, "numpy")
            got = _validation._sine_bounds(unit, objects, pick, "auto")
        for a, b in zip(got, ref, strict=True):
            assert np.array_equal(a, b, equal_nan=True)
        if count == 1:  # one problem: the whole C part of the rule
            with np.errstate(all="ignore"):
                c_terms = compiled_refine.spread_terms(image, objects, z)
                numpy_terms = _validation._spread_terms(image, objects, z)
            for a, b in zip(c_terms, numpy_terms, strict=True):
                assert np.array_equal(a, b, equal_nan=True)
        for a, b in zip(
            _validation._spread_reasons(image, objects, z, "auto"),
            _validation._spread_reasons(image, objects, z, "numpy"),
            strict=True,
        ):
            assert np.array_equal(a[0], b[0])


@needs_backend
@pytest.mark.parametrize("seed", range(3))
def test_triple_scores_are_the_numpy_ones_bit_for_bit(seed: int) -> None:
    rng = np.random.default_rng(seed)
    for trial in range(40):
        n = int(rng.choice([4, 10, 200]))
        image = rng.normal(size=(n, 2)) * 10.0 ** rng.choice([-100, 0, 100])
        objects = rng.normal(size=(n, 3)) * 10.0 ** rng.choice([-200, 0, 200])
        if trial % 4 == 0:
            objects[:, 2] = 2.0 * objects[:, 0] + 1.0  # a plane
        if trial % 5 == 0:
            objects[3] = objects[1]
            objects[2] = 2.0 * objects[1] - objects[0]  # a collinear triple
        z = 10.0 ** rng.uniform(-50, 50)
        triples = resect_module._all_triples(n, rng)
        ref = resect_module.triple_scores(image, objects, z, triples, "numpy")
        got = resect_module.triple_scores(image, objects, z, triples, "auto")
        assert np.array_equal(got, ref)
        if trial % 5 == 0 and n < 200:  # (all triples: the collinear one among them)
            assert (ref < 0).any()


@needs_backend
@pytest.mark.parametrize("seed", range(3))
def test_degenerate_is_the_numpy_test_bit_for_bit(seed: int) -> None:
    solver = importlib.import_module("resection.solver")
    rng = np.random.default_rng(seed)
    for trial in range(60):
        count = 40
        image = rng.normal(size=(count, 3, 2)) * 10.0 ** rng.choice([-300, 0, 300])
        objects = rng.normal(size=(count, 3, 3)) * 10.0 ** rng.choice([-300, 0, 300])
        z = np.abs(rng.normal(size=count)) * 10.0 ** rng.choice([-300, 0, 300])
        kind = trial % 5
        if kind == 0:
            image[:, 1] = image[:, 0]  # coincident image points
        elif kind == 1:
            objects[:, 2] = 2.0 * objects[:, 1] - objects[:, 0]  # collinear object points
        elif kind == 2:
            image[:, 2] = image[:, 1] * (1.0 + 1e-16)  # (nearly) parallel rays
        elif kind == 3:
            image[::3, 0, 0] = np.nan
            objects[::5, 1, 1] = np.inf
        with np.errstate(all="ignore"):
            ref = solver.degenerate(image, objects, z)
        got = compiled_refine.degenerate(image, objects, z, solver.PARALLEL)
        assert np.array_equal(got, ref)


@needs_backend
def test_cofactor_is_the_inverse_or_hands_over_to_pinv() -> None:
    rng = np.random.default_rng(2)
    a = rng.normal(size=(40, 6)) * np.array([1e-3, 1.0, 1e3, 1.0, 1e2, 1e-2])
    normal = a.T @ a
    got = compiled_refine.cofactor(normal)
    assert got is not None
    outer = np.outer(np.sqrt(np.diag(normal)), np.sqrt(np.diag(normal)))
    ref = np.linalg.pinv(normal / outer) / outer  # (equilibrated, as classical.precision)
    assert np.abs(got - ref).max() < 1e-12 * np.abs(ref).max()
    a[:, 5] = a[:, 4]  # rank 5: the pseudo-inverse is the answer
    assert compiled_refine.cofactor(a.T @ a) is None
    normal[2, 2] = np.nan
    assert compiled_refine.cofactor(normal) is None
