"""The benchmark's PoseLib C++ row: ``poselib::p3p`` looked up in the poselib wheel and called
from a C++ loop (``resection.bench.poselib_p3p_cpp``, the harness
``resection/bench/harness/poselib_loop.cc``) must return exactly what the Python binding
``poselib.p3p`` returns on the same inputs — which checks the stand-in types' ABI and layout
(Vector3d packing, CameraPose = alignas(32) {q (w, x, y, z), t}) — and the benchmark table must
carry the row and the same-run ratio "C export / PoseLib C++"."""

from __future__ import annotations

import ctypes
import re

import numpy as np
import pytest
from helpers import absent

from resection import bench

try:
    import poselib
except ImportError:  # the tests are marked: they skip, or fail under CI=true
    poselib = None
pytestmark = pytest.mark.needs("poselib", "c++")


@pytest.fixture(autouse=True)
def _exported() -> None:
    """The symbol the harness calls (the pinned wheel exports it)."""
    if not hasattr(ctypes.CDLL(poselib._core.__file__), bench.POSELIB_P3P_SYMBOL):
        absent(f"a poselib wheel that exports {bench.POSELIB_P3P_SYMBOL}")


@pytest.mark.parametrize("protocol", sorted(bench.PROTOCOLS))
@pytest.mark.slow
def test_cpp_loop_returns_exactly_the_python_bindings_solutions(protocol: str) -> None:
    prob = bench.PROTOCOLS[protocol](3000, np.random.default_rng(5))
    x, objects = prob.bearings(), prob.objects
    count, q, t, seconds = bench.poselib_p3p_cpp(x, objects, reps=1)
    assert np.isfinite(seconds) and seconds > 0
    ref = [poselib.p3p(x[i], objects[i]) for i in range(len(prob))]
    np.testing.assert_array_equal(count, [len(s) for s in ref])
    assert count.sum() > len(prob)  # several solutions per problem: more than slot 0 is read
    for i, sols in enumerate(ref):
        for j, s in enumerate(sols):
            np.testing.assert_array_equal(q[i, j], s.q)  # bitwise: same solver, same bytes
            np.testing.assert_array_equal(t[i, j], s.t)
        assert not q[i, len(sols) :].any() and not t[i, len(sols) :].any()


def test_bad_shapes_raise_value_error() -> None:
    with pytest.raises(ValueError, match="x and objects"):
        bench.poselib_p3p_cpp(np.zeros((2, 3, 3)), np.zeros((2, 3, 2)))


@pytest.mark.slow
def test_benchmark_row_scores_like_the_python_binding_and_gives_the_ratio() -> None:
    rows = bench.run(1500, "poselib", 0, single=5)
    by = {r["solver"]: r for r in rows}
    cpp, loop = by[bench.POSELIB_CPP], by[bench.POSELIB_LOOP]
    for key in ("n", "found", "missed", "median", "p99", "mean_solutions", "spurious"):
        assert cpp[key] == loop[key], key
    text = bench.table(rows, "poselib", 1500)
    assert f"| {bench.POSELIB_CPP} | 1500 |" in text
    m = re.search(r"C export \(C loop\) / poselib::p3p \(C\+\+ loop\), same run: ([0-9.]+)×", text)
    assert m, text
    ratio = by[bench.C_EXPORT]["ns"] / cpp["ns"]
    assert float(m.group(1)) == pytest.approx(ratio, abs=0.006)


@pytest.mark.slow
def test_unavailable_solver_is_reported_not_fatal() -> None:
    def missing(prob: bench.Problems) -> tuple[bench.Solutions, float]:
        raise bench.SolverUnavailable("no such thing here")

    solvers = {bench.C_EXPORT: bench.solve_c, bench.POSELIB_CPP: missing}
    rows = bench.run(200, "poselib", 0, solvers=solvers)
    assert rows[1] == {"solver": bench.POSELIB_CPP, "unavailable": "no such thing here"}
    text = bench.table(rows, "poselib", 200)
    assert f"| {bench.POSELIB_CPP} | not run: no such thing here |" in text
    assert "same run: – the time per solve" in text
