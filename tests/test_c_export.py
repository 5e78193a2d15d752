"""The generated C99 export: compiles warning-free with the required flags, and agrees with the
numpy solver on 10,000 random problems (compiled with the system compiler into tmp_path,
loaded with ctypes)."""

from __future__ import annotations

import re
import subprocess
from pathlib import Path

import numpy as np
import pytest

import resection
from resection import bench, c_export
from resection.bench import aerial_protocol, poselib_protocol

pytestmark = pytest.mark.needs("compiler")


@pytest.fixture(scope="module")
def solve(tmp_path_factory: pytest.TempPathFactory):
    # build() fails on any compiler warning with -std=c99 -O2 -Wall -Wextra -pedantic
    lib = c_export.build(tmp_path_factory.mktemp("c_export"))
    return c_export.load(lib)


@pytest.mark.slow
def test_compiles_cleanly_as_c99_with_warnings_as_errors(tmp_path: Path) -> None:
    c_export.build(tmp_path, extra=("-Werror",))


def test_header_declares_exactly_the_api() -> None:
    header = c_export.HEADER.read_text()
    decls = re.findall(r"^int \w+\(.*?\);", header, flags=re.S | re.M)
    assert [" ".join(d.split()) for d in decls] == [
        "int resection_p3p(const double image[3][2], const double object[3][3], "
        "double camera_constant, double rotation[4][3][3], double centre[4][3]);",
        # the same with the scale factors (for the compiled backend's P3PBatch.scales)
        "int resection_p3p_scales(const double image[3][2], const double object[3][3], "
        "double camera_constant, double rotation[4][3][3], double centre[4][3], "
        "double scales[4][3]);",
        # resection_p3p on n problems
        "int resection_p3p_batch(long n, const double (*image)[3][2], "
        "const double (*object)[3][3], const double *camera_constant, "
        "double (*rotation)[4][3][3], double (*centre)[4][3], int *count);",
        # the same with the scale factors (the compiled backend's entry point)
        "int resection_p3p_batch_scales(long n, const double (*image)[3][2], "
        "const double (*object)[3][3], const double *camera_constant, "
        "double (*rotation)[4][3][3], double (*centre)[4][3], double (*scales)[4][3], "
        "int *count);",
    ]
    src = c_export.SOURCE.read_text()
    assert "malloc" not in src and "free(" not in src
    # no mutable file-scope state: only const tables and functions at file scope
    for line in src.splitlines():
        if re.match(r"^(static )?(double|int)\s+\w+\s*(\[|=|;)", line):
            pytest.fail(f"file-scope variable in generated C: {line}")


@pytest.mark.parametrize(
    ("protocol", "n", "seed", "p999"),
    [(poselib_protocol, 10_000, 21, 1e-11), (aerial_protocol, 2_000, 22, 1e-7)],
)
@pytest.mark.slow
def test_agrees_with_numpy(solve, protocol, n: int, seed: int, p999: float) -> None:
    # Same solution counts (up to rare near-double roots); the same poses up to rounding.
    # The two evaluate the same kernels in different orders (and libm vs numpy cbrt/acos),
    # so on ill-conditioned problems (flat terrain, near-double roots) they differ at the
    # problem's own error level: the bound is on the 99.9th percentile, with a loose bound
    # on the worst case.
    prob = protocol(n, np.random.default_rng(seed))
    # the numpy backend: the compiled one is this same C source (tests/test_compiled.py)
    res = resection.p3p_batch(prob.image, prob.objects, prob.camera_constant, backend="numpy")
    count_mismatch, diff_r, diff_c = 0, [], []
    for i in range(n):
        rot, cen = solve(prob.image[i], prob.objects[i], prob.camera_constant[i])
        k = int(res.count[i])
        if len(rot) != k:
            # only in near-degenerate problems (near-double roots, nearly collinear points) may
            # one side resolve a solution the other drops: all must still reproduce the rays
            count_mismatch += 1
            sub = prob[i : i + 1]
            for r_, c_ in ((rot, cen), (res.rotation[i, :k], res.centre[i, :k])):
                sol = bench.Solutions(r_[None], c_[None], np.ones((1, len(r_)), dtype=bool))
                assert np.all(bench.ray_errors(sol, sub) < 1e-6)
            continue
        scale = np.linalg.norm(prob.centre[i] - prob.objects[i].mean(axis=0))
        for j in range(k):
            diff_r.append(float(np.abs(rot[j] - res.rotation[i, j]).max()))
            diff_c.append(float(np.abs(cen[j] - res.centre[i, j]).max() / scale))
    assert count_mismatch <= n // 1000
    assert len(diff_r) > n  # more than one solution per problem on average
    for d in (np.array(diff_r), np.array(diff_c)):
        assert np.median(d) < 1e-14
        assert np.percentile(d, 99.9) < p999
        assert d.max() < 1e-5


def test_bad_input_gives_no_solution(solve) -> None:
    image = np.array([[0.1, 0.2], [-0.3, 0.1], [0.2, -0.25]])
    objects = np.array([[1.0, 2.0, -5.0], [0.0, 1.0, -6.0], [2.0, 0.5, -5.5]])
    assert len(solve(image, objects, 1.0)[0]) >= 1
    for z in (0.0, -1.0, np.nan, np.inf):
        assert len(solve(image, objects, z)[0]) == 0
    bad = image.copy()
    bad[1, 0] = np.nan
    assert len(solve(bad, objects, 1.0)[0]) == 0
    assert len(solve(image, np.zeros((3, 3)), 1.0)[0]) == 0


DRIVER = (
    Path(__file__).resolve().parents[1] / "derivations" / "codegen" / "c" / "resection_p3p_driver.c"
)


@pytest.mark.slow
def test_driver_compiles_on_its_own_with_warnings_as_errors(tmp_path: Path) -> None:
    """The hand-written driver is a real C file: against the generated kernels header (which
    the export has in place of its #include) it compiles cleanly by itself."""
    from derivations import codegen

    (tmp_path / "resection_p3p_kernels.h").write_text(codegen.c_kernels_header())
    cmd = [c_export.compiler(), *c_export.CFLAGS, "-Werror", f"-I{tmp_path}"]
    cmd += [f"-I{c_export.SOURCE_DIR}", "-c", str(DRIVER), "-o", str(tmp_path / "driver.o")]
    res = subprocess.run(cmd, capture_output=True, text=True, check=False)
    assert res.returncode == 0 and not res.stderr.strip(), res.stderr


def _functions(text: str) -> dict[str, int]:
    """Function name -> number of lines (signature to closing brace) of C at file scope."""
    out, name, start = {}, None, 0
    for n, line in enumerate(text.splitlines()):
        match = re.match(r"^(?:static )?(?:inline )?(?:int|long|double|void) (\w+)\(", line)
        if match:
            name, start = match.group(1), n
        elif line == "}" and name:
            out[name], name = n - start + 1, None
    return out


def test_driver_is_split_into_the_named_stages() -> None:
    lengths = _functions(DRIVER.read_text())
    stages = ("rp3p_normalise", "rp3p_candidates", "rp3p_polish", "rp3p_rotation", "rp3p_collect")
    assert set(stages) <= set(lengths), set(stages) - set(lengths)
    assert {"rp3p_same_root", "rp3p_physical", "rp3p_block", "rp3p_prep_quartic"} <= set(lengths)
    assert max(lengths.values()) <= 60, lengths
    assert lengths["resection_p3p_scales"] <= 30  # a sequence of stage calls


def test_driver_addresses_kernel_arrays_by_generated_offsets() -> None:
    text = re.sub(r"/\*.*?\*/", "", DRIVER.read_text(), flags=re.S)  # the code, no comments
    assert not re.findall(r"\[\d+ *\+", text)  # no in[9 + i]
    for buffer in ("in", "ain", "cin", "q0", "trial", "data", "gd", "sides", "quad", "qin"):
        assert not re.findall(rf"\b{buffer}\[\d", text), buffer  # no in[28], cin[9]
    assert not re.findall(r"\d+e-\d+", text)  # every tolerance is a generated constant


def test_layout_offsets_are_the_kernels_inputs_and_outputs() -> None:
    from derivations import codegen
    from derivations.codegen.c_backend import BLOCKS

    defines = dict(re.findall(r"^#define (RP3P_\w+) (\S+)$", c_export.SOURCE.read_text(), re.M))
    for kern in codegen.c_kernels():
        for side, names in (("IN", kern.input_names), ("OUT", kern.output_names)):
            prefix = f"RP3P_{kern.name.upper()}_{side}"
            assert int(defines[f"{prefix}_SIZE"]) == len(names)
            for i, name in enumerate(names):
                assert int(defines[f"{prefix}_{name}"]) == i, (prefix, name)
            for block, members in BLOCKS.items():
                if f"{prefix}_{block}" in defines:
                    at = int(defines[f"{prefix}_{block}"])
                    assert tuple(names[at : at + len(members)]) == members, (prefix, block)
    # every offset the driver names exists (an undefined macro would be 0 in its #if checks)
    named = set(re.findall(r"^#define (RP3P_\w+)", c_export.SOURCE.read_text(), re.M))
    assert set(re.findall(r"\bRP3P_\w+", DRIVER.read_text())) <= named


def test_shared_constants_reach_both_drivers() -> None:
    """Defined once (derivations.codegen.constants), emitted into _generated/constants.py and
    as #defines into C; the numpy drivers use the generated values."""
    import importlib

    from derivations.codegen.constants import SOLVER
    from resection import quartic
    from resection._generated import constants, kernels

    p3p_module = importlib.import_module("resection.solver")
    defines = dict(re.findall(r"^#define RP3P_(\w+) (\S+)$", c_export.SOURCE.read_text(), re.M))
    for c in SOLVER:
        assert getattr(constants, c.name) == c.value, c.name
        assert defines[c.name] == repr(c.value), c.name
        owner = quartic if hasattr(quartic, c.name) else p3p_module
        assert getattr(owner, c.name) == c.value, f"{owner.__name__}.{c.name}"
    assert int(defines["FALLBACK_INDEX"]) == kernels.FALLBACK_INDEX
