"""The compiled backend ``resection._p3p_c`` (setup.py) and its loader ``resection.compiled``.

Built at install time wherever a C compiler exists: then its absence is a failure, not a skip.
It must agree with the numpy solver and with the ctypes-loaded C export on 20,000 problems of
each benchmark protocol (the statistical criteria of tests/test_c_export.py), keep the
P3PBatch conventions, reject bad buffers naming the argument, release the GIL, and refuse a
build that is older than the generated source.
"""

from __future__ import annotations

import array
import hashlib
import importlib
import subprocess
import sys
import threading
import time
import warnings
from pathlib import Path

import numpy as np
import pytest
from helpers import absent

from resection import bench, c_export, compiled
from resection.bench import aerial_protocol, poselib_protocol

numpy_p3p = importlib.import_module("resection.solver")

needs_backend = pytest.mark.needs("compiler")


@pytest.fixture(scope="module")
def ctypes_solve(tmp_path_factory: pytest.TempPathFactory):
    return c_export.load(c_export.build(tmp_path_factory.mktemp("c_export")))


@needs_backend
def test_extension_is_built_from_the_current_source() -> None:
    # a compiler exists, so `pip install -e .` must have built it (CI must not lose it silently)
    assert compiled.available(), compiled.reason()
    assert compiled.reason() == ""
    module = importlib.import_module("resection._p3p_c")
    digest = hashlib.sha256(compiled.SOURCE.read_bytes()).hexdigest()
    assert module.SOURCE_DIGEST == digest
    # the editable install's build sits next to the sources it was compiled from
    assert Path(module.__file__).parent == compiled.SOURCE.parent.parent.parent


def _compare(n: int, counts, rot, cen, ref_counts, ref_rot, ref_cen, prob, p999: float) -> None:
    """tests/test_c_export.py's criteria, for (N, 4, ...) results: equal solution counts but
    in at most n/1000 problems (where both sides' solutions must reproduce the rays); on the
    rest, max |ΔR| and |ΔX0| / object distance with median < 1e-14, 99.9th percentile < p999,
    worst case < 1e-5, over more than one solution per problem on average."""
    mismatch = np.nonzero(counts != ref_counts)[0]
    assert mismatch.size <= n // 1000
    for i in mismatch:
        sub = prob[i : i + 1]
        for r_, c_, k in ((rot, cen, counts[i]), (ref_rot, ref_cen, ref_counts[i])):
            sol = bench.Solutions(r_[i : i + 1, :k], c_[i : i + 1, :k], np.ones((1, k), bool))
            assert np.all(bench.ray_errors(sol, sub) < 1e-6)
    same = counts == ref_counts
    slots = same[:, None] & (np.arange(4) < counts[:, None])
    scale = np.linalg.norm(prob.centre - prob.objects.mean(axis=1), axis=-1)
    diff_r = np.abs(rot - ref_rot).max(axis=(2, 3))[slots]
    diff_c = (np.abs(cen - ref_cen).max(axis=2) / scale[:, None])[slots]
    assert diff_r.size > n
    for d in (diff_r, diff_c):
        assert np.median(d) < 1e-14
        assert np.percentile(d, 99.9) < p999
        assert d.max() < 1e-5


PROTOCOLS = [(poselib_protocol, 20_000, 31, 1e-11), (aerial_protocol, 20_000, 32, 1e-7)]


@needs_backend
@pytest.mark.parametrize(("protocol", "n", "seed", "p999"), PROTOCOLS)
@pytest.mark.slow
def test_agrees_with_numpy_and_c_export(ctypes_solve, protocol, n, seed, p999) -> None:
    prob = protocol(n, np.random.default_rng(seed))
    rot, cen, valid, lam = compiled.solve_batch(
        prob.image, prob.objects, prob.camera_constant, scales=True
    )
    counts = valid.sum(axis=1)
    # the numpy implementation itself (p3p_batch may dispatch to the compiled backend)
    ref = numpy_p3p._solve(prob.image, prob.objects, prob.camera_constant)
    _compare(n, counts, rot, cen, ref.count, ref.rotation, ref.centre, prob, p999)
    # scale factors against the numpy solver's λ, as the length error
    # |Δλ_i| |v_i| relative to the coordinates' size: X_i − X0 cancels digits where the
    # coordinates are far larger than the ranges (aerial: 5·10⁶ m against 10³ m)
    slots = (counts == ref.count)[:, None] & valid
    norm_v = np.linalg.norm(np.concatenate([prob.image, -prob.camera_constant[:, None, None]
                                            * np.ones((n, 3, 1))], -1), axis=-1)  # fmt: skip
    size = np.maximum(np.abs(prob.objects).max(axis=(1, 2)), np.abs(prob.centre).max(axis=1))
    err = (np.abs(lam - ref.scales) * norm_v[:, None, :]).max(axis=-1) / size[:, None]
    assert np.median(err[slots]) < 1e-14
    assert np.percentile(err[slots], 99.9) < p999
    # the same C source through ctypes, one problem per call
    c_rot, c_cen = np.zeros((n, 4, 3, 3)), np.zeros((n, 4, 3))
    c_counts = np.zeros(n, dtype=int)
    for i in range(n):
        r_, c_ = ctypes_solve(prob.image[i], prob.objects[i], prob.camera_constant[i])
        c_counts[i] = len(r_)
        c_rot[i, : len(r_)], c_cen[i, : len(r_)] = r_, c_
    _compare(n, counts, rot, cen, c_counts, c_rot, c_cen, prob, p999)
    # bit for bit, although the extension is built with -O3 and the export here with -O2
    # (C99 mode contracts no multiply-adds; setup.py relies on this)
    assert np.array_equal(counts, c_counts)
    assert np.array_equal(rot, c_rot) and np.array_equal(cen, c_cen)


@needs_backend
def test_batch_conventions() -> None:
    # P3PBatch's: valid solutions first (a prefix of the four slots), by increasing λ1,
    # exact zeros in every slot that is not valid; scale factors consistent with eq. 1
    prob = poselib_protocol(5_000, np.random.default_rng(33))
    rot, cen, valid, lam = compiled.solve_batch(
        prob.image, prob.objects, prob.camera_constant, scales=True
    )
    assert rot.shape == (5_000, 4, 3, 3) and cen.shape == (5_000, 4, 3)
    assert valid.shape == (5_000, 4) and valid.dtype == bool
    assert np.all(valid[:, 1:] <= valid[:, :-1])
    assert np.all(rot[~valid] == 0) and np.all(cen[~valid] == 0) and np.all(lam[~valid] == 0)
    l1 = np.where(valid, lam[..., 0], np.inf)
    assert np.all(l1[:, 1:] >= l1[:, :-1])
    v = np.concatenate([prob.image, -np.ones((5_000, 3, 1))], axis=-1)
    pred = cen[:, :, None, :] + lam[..., None] * np.einsum("nsij,nkj->nski", rot, v)
    err = np.abs(pred - prob.objects[:, None]).max(axis=(2, 3))[valid]
    assert err.max() < 1e-6  # eq. 1 reproduces the object points
    # the rotations are rotations
    gram = np.einsum("nsji,nsjk->nsik", rot, rot)[valid]
    assert np.abs(gram - np.eye(3)).max() < 1e-12
    assert np.abs(np.linalg.det(rot[valid]) - 1).max() < 1e-12
    # a result from the defaults matches (no scales requested)
    rot2, cen2, valid2 = compiled.solve_batch(prob.image, prob.objects, prob.camera_constant)
    assert np.array_equal(rot2, rot) and np.array_equal(cen2, cen)
    assert np.array_equal(valid2, valid)


@needs_backend
@pytest.mark.parametrize("factor", [1e-300, 1e-200, 1e200, 1e300])
def test_scale_factors_without_overflow(factor: float) -> None:
    # the scale factors scale with the object, as eq. 1 says, at sizes whose squares
    # overflow (underflow)
    prob = poselib_protocol(1_000, np.random.default_rng(42))
    *_, valid, lam = compiled.solve_batch(
        prob.image, prob.objects, prob.camera_constant, scales=True
    )
    *_, valid_s, lam_s = compiled.solve_batch(
        prob.image, prob.objects * factor, prob.camera_constant, scales=True
    )
    same = (valid == valid_s).all(axis=1)
    assert same.mean() > 0.999
    slots = same[:, None] & valid
    assert np.all(np.isfinite(lam_s))
    assert np.abs(lam_s[slots] / factor / lam[slots] - 1).max() < 1e-9


@needs_backend
def test_principal_point_and_scalar_camera_constant() -> None:
    prob = aerial_protocol(500, np.random.default_rng(34))
    z = float(prob.camera_constant[0])
    for pp in (np.array([0.01, -0.02]), np.random.default_rng(35).normal(0, 0.01, (500, 2))):
        shifted = prob.image + (pp if pp.ndim == 1 else pp[:, None, :])
        got = compiled.solve_batch(shifted, prob.objects, z, pp)
        reduced = shifted - (pp if pp.ndim == 1 else pp[:, None, :])
        want = compiled.solve_batch(reduced, prob.objects, prob.camera_constant)
        for a, b in zip(got, want, strict=True):
            assert np.array_equal(a, b)
    # one camera constant for all problems, as any scalar
    want = compiled.solve_batch(prob.image, prob.objects, prob.camera_constant)
    for scalar in (z, np.float64(z), np.asarray(z), [z] * 500):
        got = compiled.solve_batch(prob.image, prob.objects, scalar)
        for a, b in zip(got, want, strict=True):
            assert np.array_equal(a, b)
    with pytest.raises(ValueError, match=r"^principal_point: expected shape"):
        compiled.solve_batch(prob.image, prob.objects, z, np.zeros(3))


@needs_backend
def test_bad_values_give_no_solution_never_nan() -> None:
    prob = poselib_protocol(8, np.random.default_rng(36))
    image, objects, z = prob.image.copy(), prob.objects.copy(), prob.camera_constant.copy()
    image[0, 1, 0] = np.nan
    objects[1, 2, 2] = np.inf
    z[2], z[3], z[4] = 0.0, -1.0, np.nan
    objects[5] = 1.0  # coincident points
    rot, cen, valid = compiled.solve_batch(image, objects, z)
    assert not valid[:6].any()
    assert valid[6:].any(axis=1).all()
    assert np.all(np.isfinite(rot)) and np.all(np.isfinite(cen))


@needs_backend
@pytest.mark.parametrize(("protocol", "seed"), [(poselib_protocol, 38), (aerial_protocol, 39)])
def test_batch_gives_the_portable_per_problem_results(ctypes_solve, protocol, seed) -> None:
    # the extension runs resection_p3p_batch_scales, in its AVX2 + FMA build where the CPU
    # has both (VECTOR_BUILD); the portable C export's resection_p3p, per problem through
    # ctypes, gives the same results bit for bit, also where values are bad (a batch mixes
    # lanes that fail, finish or go to the single solver); asking for scales changes nothing
    prob = protocol(10_000, np.random.default_rng(seed))
    image, objects, z = prob.image.copy(), prob.objects.copy(), prob.camera_constant.copy()
    k = np.arange(len(z))
    image[k % 7 == 1, 0, 1] = np.nan
    objects[k % 11 == 2] = 0.0
    objects[k % 17 == 3] *= 1e300
    z[k % 19 == 4] = -1.0
    batch = compiled.solve_batch(image, objects, z)
    with_scales = compiled.solve_batch(image, objects, z, scales=True)[:3]
    for a, b in zip(batch, with_scales, strict=True):
        assert a.tobytes() == b.tobytes()
    rot, cen, valid = batch
    assert valid.sum() > len(z)
    for i in range(len(z)):
        r, c = ctypes_solve(image[i], objects[i], z[i])
        n = len(r)
        assert valid[i].sum() == n and valid[i, :n].all()
        assert rot[i, :n].tobytes() == r.tobytes() and cen[i, :n].tobytes() == c.tobytes()


@needs_backend
def test_vector_build_is_the_widest_this_cpu_runs() -> None:
    # where GCC builds the extension on an x86-64 CPU with AVX2 and FMA the batch runs the AVX2
    # build (so the bit-for-bit tests above exercise it); elsewhere the portable one
    module = importlib.import_module("resection._p3p_c")
    assert module.VECTOR_BUILD in ("avx2+fma", "portable")
    cpu = Path("/proc/cpuinfo")
    flags = cpu.read_text().split() if cpu.exists() else []
    macros = subprocess.run(
        [c_export.compiler(), "-dM", "-E", "-"], input="", capture_output=True, text=True
    ).stdout
    gcc = "#define __GNUC__" in macros and "__clang__" not in macros
    if "avx2" in flags and "fma" in flags and gcc and "__x86_64__" in macros:
        assert module.VECTOR_BUILD == "avx2+fma"


@needs_backend
def test_any_buffer_object_works() -> None:
    # the extension takes the buffer protocol, not numpy arrays: array.array via memoryview
    prob = poselib_protocol(3, np.random.default_rng(37))

    def buf(a: np.ndarray, code: str = "d"):
        return memoryview(array.array(code, a.ravel().tolist())).cast("B").cast(code, a.shape)

    out = [np.zeros((3, 4, 3, 3)), np.zeros((3, 4, 3)), np.zeros(3, dtype=np.intc)]
    raw = [buf(o, "i" if o.dtype == np.intc else "d") for o in out]
    ext = importlib.import_module("resection._p3p_c")
    ext.solve(buf(prob.image), buf(prob.objects), buf(prob.camera_constant), *raw)
    rot, cen, valid = compiled.solve_batch(prob.image, prob.objects, prob.camera_constant)
    assert np.array_equal(np.asarray(raw[0]), rot)
    assert np.array_equal(np.asarray(raw[1]), cen)
    assert np.array_equal(np.asarray(raw[2]), valid.sum(axis=1))


def _good(n: int = 2) -> list:
    prob = poselib_protocol(n, np.random.default_rng(38))
    return [
        prob.image.copy(),
        prob.objects.copy(),
        prob.camera_constant.copy(),
        np.zeros((n, 4, 3, 3)),
        np.zeros((n, 4, 3)),
        np.zeros(n, dtype=np.intc),
    ]


def _readonly(a: np.ndarray) -> np.ndarray:
    a = a.copy()
    a.setflags(write=False)
    return a


NAMES = ["image", "objects", "camera_constant", "rotation_out", "centre_out", "count_out"]


@needs_backend
@pytest.mark.parametrize(
    ("index", "bad", "error", "message"),
    [
        (0, lambda a: a.tolist(), TypeError, "buffer protocol"),
        (0, lambda a: a.astype(np.float32), TypeError, "float64"),
        (1, lambda a: a.astype(np.int64), TypeError, "float64"),
        (5, lambda a: a.astype(np.int64), TypeError, "C int"),
        (0, lambda a: a.reshape(2, 6), ValueError, "expected 3 dimensions"),
        (1, lambda a: a[:, :, :2].copy(), ValueError, "dimension 2 must be 3"),
        (2, lambda a: np.ones(3), ValueError, "expected 2 problems"),
        (3, lambda a: np.zeros((3, 4, 3, 3)), ValueError, "expected 2 problems"),
        (4, lambda a: np.zeros((2, 3, 3)), ValueError, "dimension 1 must be 4"),
        (0, lambda a: np.asfortranarray(a), ValueError, "C-contiguous"),
        (1, lambda a: np.zeros((2, 3, 6))[:, :, ::2], ValueError, "C-contiguous"),
        (3, lambda a: _readonly(a), ValueError, "read-only"),
        (5, lambda a: np.frombuffer(bytes(8), dtype=np.intc), ValueError, "read-only"),
    ],
)
def test_bad_buffers_name_the_argument(index, bad, error, message) -> None:
    ext = importlib.import_module("resection._p3p_c")
    args = _good()
    args[index] = bad(args[index])
    with pytest.raises(error, match=f"^{NAMES[index]}: .*{message}"):
        ext.solve(*args)
    # and through solve_batch, where the inputs go through unchanged
    if index < 3 and error is ValueError and message != "C-contiguous":
        with pytest.raises(ValueError, match=f"^{NAMES[index]}: "):
            compiled.solve_batch(*args[:3])


@needs_backend
def test_bad_arguments_to_solve_batch() -> None:
    image, objects, z = _good()[:3]
    with pytest.raises(ValueError, match=r"^image: not a real array"):
        compiled.solve_batch(image + 0j, objects, z)
    with pytest.raises(ValueError, match=r"^objects: not a real array"):
        compiled.solve_batch(image, [["a"]], z)
    with pytest.raises(ValueError, match=r"^camera_constant: expected 1 dimensions"):
        compiled.solve_batch(image, objects, np.ones((2, 1)))
    with pytest.raises(TypeError):
        importlib.import_module("resection._p3p_c").solve(image, objects, z)
    # lists and float32 are converted (copied) by solve_batch; Fortran order too
    ref = compiled.solve_batch(image, objects, z)
    for got in (
        compiled.solve_batch(image.tolist(), np.asfortranarray(objects), z.astype(np.float32)),
    ):
        for a, b in zip(got, ref, strict=True):
            assert np.array_equal(a, b)


@needs_backend
@pytest.mark.slow
def test_the_loop_releases_the_gil() -> None:
    # While one thread is inside the C loop (~0.2 s), this thread keeps running: the longest
    # pause between its iterations stays far below the call's duration (it would be the
    # whole call with the GIL held).
    one = poselib_protocol(1, np.random.default_rng(39))
    n = 300_000
    args = [np.ascontiguousarray(np.broadcast_to(a, (n, *a.shape[1:]))) for a in
            (one.image, one.objects, one.camera_constant)]  # fmt: skip
    started, span = threading.Event(), []

    def work() -> None:
        started.set()
        t0 = time.perf_counter()
        compiled.solve_batch(*args)
        span.append((t0, time.perf_counter()))

    thread = threading.Thread(target=work)
    thread.start()
    started.wait()
    stamps = []
    while thread.is_alive():
        stamps.append(time.perf_counter())
    thread.join()
    (t0, t1), = span  # fmt: skip
    inside = np.array([t for t in stamps if t0 <= t <= t1])
    gaps = np.diff(np.concatenate([[t0], inside, [t1]]))
    assert inside.size > 100
    assert gaps.max() < 0.25 * (t1 - t0)


@needs_backend
def test_concurrent_calls_give_the_sequential_results() -> None:
    # the solver has no global state: threads solving parts at once (GIL released) change
    # nothing, bit for bit
    prob = aerial_protocol(8_000, np.random.default_rng(40))
    whole = compiled.solve_batch(prob.image, prob.objects, prob.camera_constant)
    parts: dict[int, tuple] = {}

    def work(k: int) -> None:
        sl = slice(2_000 * k, 2_000 * (k + 1))
        parts[k] = compiled.solve_batch(prob.image[sl], prob.objects[sl], prob.camera_constant[sl])

    threads = [threading.Thread(target=work, args=(k,)) for k in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    for j in range(3):
        assert np.array_equal(np.concatenate([parts[k][j] for k in range(4)]), whole[j])
    # the same split done by solve_batch itself
    for threads in (2, 3):
        split = compiled.solve_batch(
            prob.image, prob.objects, prob.camera_constant, scales=True, threads=threads
        )
        for a, b in zip(split[:3], whole, strict=True):
            assert np.array_equal(a, b)
        assert np.array_equal(split[3][~whole[2]], np.zeros((np.sum(~whole[2]), 3)))


@pytest.fixture
def fresh_loader(monkeypatch: pytest.MonkeyPatch):
    """The loader's cached state discarded for the test, restored afterwards."""
    monkeypatch.setattr(compiled.EXTENSION, "_verdict", None)
    return monkeypatch


@needs_backend
def test_stale_build_is_refused_with_one_warning(fresh_loader) -> None:
    fresh_loader.setattr(compiled.EXTENSION, "digest", lambda: "0" * 64)
    with pytest.warns(RuntimeWarning, match=r"stale build.*re-run `pip install -e \.`") as seen:
        assert not compiled.available()
    assert seen[0].filename == __file__  # the warning names the caller
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # once: no second warning
        assert not compiled.available()
        why = compiled.reason()
    assert "stale build" in why and "0" * 64 in why
    assert importlib.import_module("resection._p3p_c").SOURCE_DIGEST in why
    with pytest.raises(RuntimeError, match="stale build"):
        compiled.solve_batch(*_good()[:3])


def test_missing_source_is_refused(fresh_loader) -> None:
    fresh_loader.setattr(compiled.EXTENSION, "source", Path("/nonexistent/resection_p3p.c"))
    if importlib.util.find_spec("resection._p3p_c") is None:
        absent("the compiled P3P extension (built at install where a C compiler is present)")
    with pytest.warns(RuntimeWarning, match="cannot verify"):
        assert not compiled.available()


def test_missing_extension_is_reported_without_warning(fresh_loader) -> None:
    fresh_loader.setitem(sys.modules, "resection._p3p_c", None)  # import fails
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert not compiled.available()
    assert "not built" in compiled.reason() and "pip install -e ." in compiled.reason()
    with pytest.raises(RuntimeError, match="not built"):
        compiled.solve_batch(*_good()[:3])
