"""One problem in plain floats (``resection.single``) and its C twins: the readings, checks
and tests of ``p3p`` give what the array versions give, on every class of input.

- ``single.floats`` reads what ``finite_array`` reads and refuses what it refuses, with the
  same message (plain arrays and nested sequences by the fast reading, the rest by the
  generic one);
- ``single.check_distinct`` refuses exactly the problems that ``solver.degenerate`` (numpy)
  and ``compiled_refine.degenerate`` (C) flag, near each threshold and at 1e±300 (where
  x/z overflows, ``p3p`` refuses by the spread rule instead);
- ``compiled_refine.points_at_centre`` (C) flags what ``single.points_at_centre_of`` flags,
  bit for bit, and what ``_validation.points_at_centre`` (numpy) flags;
- ``single.inside`` is the final guard's test;
- ``p3p`` gives the same poses, bit for bit, whichever reading its input takes, with and
  without the compiled helpers, and the same as ``p3p_batch``.
"""

from __future__ import annotations

import fractions
import importlib
import warnings

import numpy as np
import pytest

import resection
from resection import _validation, c_export, compiled_refine, single

solver = importlib.import_module("resection.solver")

needs_helpers = pytest.mark.needs("compiler", "refine_helpers")

GOOD = np.array([[0.1, 0.2], [-0.2, 0.15], [0.05, -0.25]])


def _variants() -> list[object]:
    """Values offered as a (3, 2) image: every reading, every fault."""
    nan, inf = float("nan"), float("inf")
    rows = GOOD.tolist()
    values: list[object] = [
        GOOD,
        rows,
        tuple(tuple(r) for r in rows),
        [tuple(r) for r in rows],
        GOOD.astype(np.float32),
        GOOD.T.copy().T,  # (not C-contiguous)
        [[1, 2], [3, 4], [5, 6]],  # ints
        [[np.float64(0.5), 0.25], [0.1, 0.2], [0.3, 0.4]],
        [[fractions.Fraction(1, 3), 0.0], [0.1, 0.2], [0.3, 0.4]],
        [[1e308, 1e308], [1e308, 1e308], [1e308, 1e308]],  # (their sum overflows)
        [[10**400, 0.0], [0.1, 0.2], [0.3, 0.4]],
        [[True, 0.0], [0.1, 0.2], [0.3, 0.4]],
        [[1j, 0.0], [0.1, 0.2], [0.3, 0.4]],
        [["0.1", 0.0], [0.1, 0.2], [0.3, 0.4]],
        [[None, 0.0], [0.1, 0.2], [0.3, 0.4]],
        [[0.1, 0.2], [0.3, 0.4]],
        [[0.1, 0.2, 0.0], [0.3, 0.4, 0.0], [0.5, 0.6, 0.0]],
        [[0.1, 0.2], [0.3], [0.5, 0.6]],
        [0.1, 0.2, 0.3, 0.4, 0.5, 0.6],
        GOOD.reshape(6),
        np.ma.masked_array(GOOD),
        None,
        "image",
        0.5,
    ]
    for bad in (nan, inf, -inf):
        for i in range(3):
            for j in range(2):
                v = [list(r) for r in rows]
                v[i][j] = bad
                values += [v, np.array(v)]
    return values


def _outcome(read, value) -> object:
    try:
        return ("value", read(value))
    except ValueError as exc:
        return ("error", str(exc))


@pytest.mark.parametrize("index", range(len(_variants())))
def test_floats_reads_and_refuses_as_finite_array(index: int) -> None:
    value = _variants()[index]
    got = _outcome(lambda v: single.floats(v, "image_points", (3, 2)), value)
    want = _outcome(lambda v: _validation.finite_array(v, "image_points", (3, 2)).tolist(), value)
    assert got == want


@pytest.mark.parametrize(
    "value",
    [
        2.5,
        np.float64(2.5),
        3,
        np.int64(3),
        np.float32(2.5),
        np.array(2.5),
        10**400,
        float("nan"),
        float("inf"),
        True,
        "2.5",
        None,
        1j,
        [2.5],
        np.array([2.5]),
    ],
)
def test_floats_reads_a_scalar_as_finite_array(value: object) -> None:
    got = _outcome(lambda v: single.floats(v, "camera_constant", ()), value)
    want = _outcome(lambda v: float(_validation.finite_array(v, "camera_constant", ())), value)
    assert got == want
    if got[0] == "value":
        assert type(got[1]) is float


def _near_degenerate(rng: np.random.Generator, count: int, kind: int):
    """Problems on both sides of each refusal threshold, at 1e-300, 1 and 1e300."""
    image = rng.normal(size=(count, 3, 2)) * 10.0 ** rng.choice([-300, 0, 300])
    objects = rng.normal(size=(count, 3, 3)) * 10.0 ** rng.choice([-300, 0, 300])
    z = np.abs(rng.normal(size=count)) * 10.0 ** rng.choice([-300, 0, 300])
    eps = 10.0 ** rng.uniform(-17, -10, count)
    if kind == 0:  # coincident or nearly coincident image points
        image[:, 1] = image[:, 0] * (1.0 + eps[:, None] * (rng.random((count, 1)) < 0.5))
    elif kind == 1:  # collinear object points, and within 1e-10 of it (sine 1e-12)
        t = rng.uniform(-2, 2, (count, 1))
        side = objects[:, 1] - objects[:, 0]
        off = rng.normal(size=(count, 3)) * np.abs(side).max(axis=1, keepdims=True)
        objects[:, 2] = objects[:, 0] + t * side + eps[:, None] * off
    elif kind == 2:  # rays parallel to within a few ulps (PARALLEL = 16 ulps)
        image[:, 2] = image[:, 1] * (1.0 + eps[:, None])
    elif kind == 3:  # coincident object points
        objects[:, 2] = objects[:, 1]
    return image, objects, z


def _refused(image, objects, z) -> bool:
    try:
        single.check_distinct(image.tolist(), "image_points", "image", float(z))
        single.check_distinct(objects.tolist(), "object_points", "object")
    except ValueError:
        return True
    return False


@pytest.mark.parametrize("seed", range(3))
def test_check_distinct_refuses_what_degenerate_flags(seed: int) -> None:
    rng = np.random.default_rng(seed)
    compiled = c_export.compiler() is not None and compiled_refine.available()
    refusals = 0
    for trial in range(40):
        image, objects, z = _near_degenerate(rng, 25, trial % 5)
        with np.errstate(all="ignore"):
            numpy_flags = solver.degenerate(image, objects, z)
        if compiled:
            c_flags = compiled_refine.degenerate(image, objects, z, solver.PARALLEL)
            assert np.array_equal(c_flags, numpy_flags)
        got = np.array([_refused(image[n], objects[n], z[n]) for n in range(len(z))])
        with np.errstate(all="ignore"):  # (x/z beyond float64: the spread rule's refusal)
            rays = np.isfinite(image / z[:, None, None]).all(axis=(1, 2))
        assert np.array_equal(got[rays], numpy_flags[rays]), trial
        for n in np.flatnonzero(numpy_flags & ~rays & ~got):
            with pytest.raises(ValueError, match=r"camera_constant: .* exceeds"):
                resection.p3p(image[n], objects[n], z[n])
        refusals += int(got.sum())
    assert 0 < refusals < 40 * 25  # (both sides of the thresholds were met)


def _bisect(refused, lo: float, hi: float) -> float:
    """The offset where ``refused`` changes, between lo (refused) and hi (not)."""
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if refused(mid) else (lo, mid)
    return hi


def _sweep(make, lo: float, hi: float, width: float, count: int = 150) -> list:
    """Problems ``make(s)`` for offsets s dense around the threshold between lo and hi."""
    edge = _bisect(lambda s: _refused(*make(s)), lo, hi)
    return [make(edge * (1.0 + width * t)) for t in np.linspace(-1.0, 1.0, count)]


def _threshold_problems(rng: np.random.Generator) -> list:
    """Within 1e-4 (relative) of the collinearity threshold (sine 1e-12) and within 5 % of
    PARALLEL, where the last bit of a square root decides."""
    image = rng.uniform(-0.4, 0.4, (3, 2))
    objects = rng.normal(size=(3, 3))
    side, off = objects[1] - objects[0], rng.normal(size=3)
    t = rng.uniform(-2.0, 2.0)

    def collinear(s: float):
        ob = objects.copy()
        ob[2] = objects[0] + t * side + s * off
        return image, ob, 1.0

    def parallel(s: float):
        im = image.copy()
        im[2] = image[1] * (1.0 + s)
        return im, objects, 1.0

    return _sweep(collinear, 0.0, 1e-9, 1e-4) + _sweep(parallel, 0.0, 1e-12, 5e-2)


@pytest.mark.parametrize("seed", range(4))
def test_refusals_agree_at_their_thresholds(seed: int) -> None:
    cases = _threshold_problems(np.random.default_rng(seed))
    image = np.array([c[0] for c in cases])
    objects = np.array([c[1] for c in cases])
    z = np.ones(len(cases))
    got = np.array([_refused(*c) for c in cases])
    assert 0 < got.sum() < len(cases)
    assert np.array_equal(got, solver.degenerate(image, objects, z))
    if c_export.compiler() is not None and compiled_refine.available():
        assert np.array_equal(got, compiled_refine.degenerate(image, objects, z, solver.PARALLEL))


def test_p3p_and_p3p_batch_agree_where_the_last_bit_of_a_square_root_decides() -> None:
    # a sine of 1e-12 (the collinearity threshold) and a ray pair near PARALLEL by sqrt, just
    # on the other side by pow(x, 0.5): neither refused by p3p, both solved by p3p_batch
    image = np.array([[0.1, 0.2], [-0.3, 0.1], [0.2, -0.25]])
    objects = np.array(
        [
            [-1.1247072788560215, -0.34954576890543376, 0.6000946333626396],
            [-0.8407450754380514, -0.11917990482053273, -0.3306561580388119],
            [-0.7204590494094797, -0.02159721955330529, -0.7249210023527721],
        ]
    )
    rays = np.array(
        [
            [0.21945350500053226, 0.43461913313481076],
            [0.21945350500053615, 0.43461913313481243],
            [-0.2, 0.1],
        ]
    )
    flat = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.3]])
    for im, ob in ((image, objects), (rays, flat)):
        assert not _refused(im, ob, 1.0)
        for backend in ("auto", "numpy"):
            poses = resection.p3p(im, ob, 1.0, backend=backend)
            batch = resection.p3p_batch(im[None], ob[None], 1.0, backend=backend)
            assert batch.count[0] == len(poses)
            for j, pose in enumerate(poses):
                assert pose.rotation.tobytes() == batch.rotation[0, j].tobytes()


def _centre_problems(rng: np.random.Generator, n: int):
    """Views with point k = n mod 3 at λ_k = 10^e λ_max, e from -11 to -3 (both sides of
    MIN_SCALE_RATIO = 1e-7 and of the angle test's tolerance), at scales 1e-150 to 1e150;
    solutions: the true scale factors and random ones, some slots invalid."""
    rot = np.linalg.qr(rng.normal(size=(n, 3, 3)))[0]
    image = rng.uniform(-0.4, 0.4, (n, 3, 2))
    lam = rng.uniform(2.0, 10.0, (n, 3))
    k = np.arange(n) % 3
    lam[np.arange(n), k] = 10.0 ** rng.uniform(-11, -3, n) * lam.max(axis=1)
    rays = np.concatenate([image, -np.ones((n, 3, 1))], axis=-1)
    scale = 10.0 ** rng.choice([-150, 0, 150], n)
    centre = rng.uniform(-5.0, 5.0, (n, 3))
    objects = centre[:, None, :] + lam[..., None] * np.einsum("nij,nkj->nki", rot, rays)
    objects *= scale[:, None, None]
    scales = np.concatenate([lam[:, None, :], rng.uniform(0.1, 10.0, (n, 3, 3))], axis=1)
    valid = rng.random((n, 4)) < 0.5
    return image, objects, np.ones(n), scales * scale[:, None, None], valid


@needs_helpers
@pytest.mark.parametrize("seed", range(3))
def test_points_at_centre_in_c_is_the_float_test_bit_for_bit(seed: int) -> None:
    rng = np.random.default_rng(seed)
    image, objects, z, scales, valid = _centre_problems(rng, 600)
    got = compiled_refine.points_at_centre(image, objects, z, 1e-7, scales, valid)
    want = np.zeros_like(got)
    for n in range(len(z)):
        kept = scales[n][valid[n]].tolist()
        for k in single.points_at_centre_of(
            image[n].tolist(), objects[n].tolist(), 1.0, 1e-7, kept
        ):
            want[n, k] = True
    assert np.array_equal(got, want)
    assert 0 < got.sum() < got.size
    numpy_flags = _validation.points_at_centre(image, objects, z, 1e-7, scales, valid)
    assert np.array_equal(got, numpy_flags)


@needs_helpers
def test_points_at_centre_refuses_wrong_buffers() -> None:
    module = compiled_refine.EXTENSION.state()[0]
    image, objects, z, scales, valid = _centre_problems(np.random.default_rng(0), 4)
    with pytest.raises(ValueError, match="scales"):
        module.at_centre(
            image, objects, z, 1e-7, scales[:, :3].copy(), valid * 1.0, np.empty((4, 3)), 4, 4
        )


def test_inside_is_the_final_guard_test() -> None:
    rng = np.random.default_rng(4)
    edge = _validation.EDGE
    for trial in range(200):
        m = int(rng.integers(1, 5))
        rot, centre, scales = (
            rng.normal(size=(m, 3, 3)),
            rng.normal(size=(m, 3)),
            rng.normal(size=(m, 3)),
        )
        for a in (rot, centre, scales):
            if rng.random() < 0.3:
                a.flat[rng.integers(a.size)] = rng.choice(
                    [np.nan, np.inf, -np.inf, edge, -2 * edge]
                )
        batch = resection.P3PBatch(rot[None], centre[None], scales[None], np.ones((1, m), bool))
        assert single.inside(rot, centre, scales) == bool(_validation._inside(batch).all()), trial


def _problems(n: int, seed: int):
    from resection.bench import poselib_protocol

    pr = poselib_protocol(n, np.random.default_rng(seed))
    return pr.image, pr.objects, np.broadcast_to(pr.camera_constant, (n,)).astype(float)


def _poses(poses) -> list[tuple]:
    return [(p.rotation.tobytes(), p.centre.tobytes(), p.scales) for p in poses]


def test_p3p_is_the_same_whichever_reading_its_input_takes(monkeypatch) -> None:
    image, objects, z = _problems(60, 8)
    pp = np.array([0.01, -0.02])
    wants = []
    for n in range(60):
        want = _poses(resection.p3p(image[n] + pp, objects[n], float(z[n]), pp))
        for im, ob, zz, p in (
            ((image[n] + pp).tolist(), objects[n].tolist(), float(z[n]), pp.tolist()),
            (image[n] + pp, objects[n], np.float64(z[n]), tuple(pp.tolist())),
            (image[n] + pp, np.asfortranarray(objects[n]), z[n : n + 1].reshape(()), pp),
        ):
            assert _poses(resection.p3p(im, ob, zz, p)) == want, n
        wants.append(want)
    monkeypatch.setattr(compiled_refine, "available", lambda: False)  # the float tests
    for n in range(60):
        assert _poses(resection.p3p(image[n] + pp, objects[n], float(z[n]), pp)) == wants[n]


def test_p3p_gives_p3p_batch_solutions_bit_for_bit() -> None:
    image, objects, z = _problems(300, 9)
    batch = resection.p3p_batch(image, objects, z)
    for n in range(300):
        poses = resection.p3p(image[n], objects[n], float(z[n]))
        assert len(poses) == batch.count[n]
        for j, pose in enumerate(poses):
            assert pose.rotation.tobytes() == batch.rotation[n, j].tobytes()
            assert pose.centre.tobytes() == batch.centre[n, j].tobytes()
            assert pose.scales == tuple(batch.scales[n, j].tolist())


@pytest.mark.parametrize("helpers", [True, False])
def test_p3p_warns_of_a_point_at_the_centre_with_and_without_helpers(monkeypatch, helpers) -> None:
    if not helpers:
        monkeypatch.setattr(compiled_refine, "available", lambda: False)
    image, objects, z, _, _ = _centre_problems(np.random.default_rng(6), 90)
    flags = resection.p3p_batch(image, objects, z).point_at_centre
    for n in range(90):
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always", _validation.PointAtCentreWarning)
            try:
                resection.p3p(image[n], objects[n], 1.0)
            except ValueError:
                assert not flags[n].any()
                continue
        said = {int(str(w.message).split("point ")[1][0]) - 1 for w in caught}
        assert said == set(np.flatnonzero(flags[n]).tolist()), n
        assert all(w.filename == __file__ for w in caught)
    assert flags.any()


@needs_helpers
@pytest.mark.parametrize(
    "call",
    [
        lambda ext, b: ext.at_centre(b(6), b(9), b(1), 1e-7, b(3), b(1), b(3), 1, 2**60 + 1),
        lambda ext, b: ext.at_centre(b(12), b(18), b(2), 1e-7, b(6), b(2), b(6), 2**61 + 1, 1),
        lambda ext, b: ext.degenerate(b(12), b(18), b(2), 1e-15, b(2), 2**61 + 1),
        lambda ext, b: ext.spread(b(6), b(6), b(1), b(2), b(1), 2**62, 2**62, 1),
        lambda ext, b: ext.triples(b(2), 1.0, b(3), b(3), 0.0, b(1), 2**61 + 1, 1),
        lambda ext, b: ext.scores(b(9), b(3), b(2), b(3), 1.0, b(1), 2**60 + 1, 1),
        lambda ext, b: ext.at_centre(b(6), b(9), b(1), 1e-7, b(3), b(1), b(3), -1, 1),
    ],
)
def test_counts_that_overflow_a_buffer_size_are_refused(call) -> None:
    # a size computed from the counts must not wrap around to the size of the buffers given
    ext = compiled_refine.EXTENSION.state()[0]
    with pytest.raises(ValueError, match="negative or too large"):
        call(ext, lambda k: np.zeros(k))
