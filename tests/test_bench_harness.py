"""The benchmark's C timing loop (``resection/bench/harness/p3p_loop.c``) is clean C99 and
returns exactly what the C export returns through ctypes; the harnesses ship as package data."""

from __future__ import annotations

import fnmatch
import subprocess
import tomllib
from dataclasses import astuple
from importlib import resources
from pathlib import Path

import numpy as np
import pytest

from resection import bench, c_export
from resection.bench import native

ROOT = Path(__file__).resolve().parent.parent

pytestmark = pytest.mark.needs("compiler")


def test_harness_compiles_without_a_warning(tmp_path: Path) -> None:
    source = tmp_path / "p3p_loop.c"
    source.write_text(native.harness_source("p3p_loop.c"), encoding="utf-8")
    # the export itself is checked under these flags in test_c_export.py: the harness alone here
    cmd = [c_export.compiler(), *c_export.CFLAGS, "-Werror", "-fsyntax-only"]
    res = subprocess.run(
        [*cmd, f"-I{c_export.SOURCE_DIR}", str(source)], capture_output=True, text=True, check=False
    )
    assert res.returncode == 0 and not res.stderr.strip(), res.stderr


@pytest.mark.parametrize("batch", [False, True])
@pytest.mark.slow
def test_c_loop_returns_what_the_c_export_returns(tmp_path: Path, batch: bool) -> None:
    # both protocols in one set: one build of each program (batch: resection_p3p_batch)
    sets = [bench.PROTOCOLS[p](300, np.random.default_rng(11)) for p in sorted(bench.PROTOCOLS)]
    prob = bench.Problems(*(np.concatenate(f) for f in zip(*map(astuple, sets), strict=True)))
    sol, seconds = bench.solve_c(prob, reps=1, batch=batch)
    assert seconds > 0
    solve = c_export.load(c_export.build(tmp_path))
    for i in range(len(prob)):
        rot, cen = solve(prob.image[i], prob.objects[i], prob.camera_constant[i])
        k = len(rot)
        assert sol.valid[i].sum() == k and sol.valid[i, :k].all()
        np.testing.assert_array_equal(sol.rotation[i, :k], rot)  # -O3 rounds as -O2 does
        np.testing.assert_array_equal(sol.centre[i, :k], cen)


@pytest.mark.parametrize("suffix", sorted(bench.runner.VECTOR_FLAGS))
@pytest.mark.slow
def test_vector_builds_round_as_the_portable_one(suffix: str) -> None:
    """The rows built with wider vectors (AVX2 with FMA, -march=native) give the portable
    build's solutions bit for bit: ISO C contracts no a*b + c, and the lanes only change
    how many problems one instruction serves."""
    prob = bench.PROTOCOLS["aerial"](2_000, np.random.default_rng(12))
    flags = bench.runner.VECTOR_FLAGS[suffix]
    for batch in (False, True):
        base = native.c_loop(prob.image, prob.objects, prob.camera_constant, 1, batch=batch)
        try:
            wide = native.c_loop(
                prob.image, prob.objects, prob.camera_constant, 1, batch=batch, extra_flags=flags
            )
        except native.SolverUnavailable as e:
            pytest.skip(f"{flags} not available here: {e}")
        assert np.array_equal(base[0], wide[0])
        slots = np.arange(4) < base[0][:, None]
        for a, b in zip(base[1:3], wide[1:3], strict=True):
            assert a[slots].tobytes() == b[slots].tobytes()


def test_harnesses_are_package_data() -> None:
    patterns = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))["tool"][
        "setuptools"
    ]["package-data"]["resection"]
    files = [p.name for p in (resources.files("resection.bench") / "harness").iterdir()]
    assert sorted(files) == ["p3p_loop.c", "poselib_loop.cc"]
    for name in files:
        assert any(fnmatch.fnmatch(f"bench/harness/{name}", p) for p in patterns), name
