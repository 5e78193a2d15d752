"""The input contract under attack: finite input whose pose does not fit in float64 is
refused (p3p, resect) or has no valid solution (p3p_batch), never returned as inf or NaN;
every public argument is checked to a ValueError naming it; the command lines end every
failure with one line and exit status 2, read bounded input with editor line numbers; the
exact eliminant reads any spelling of a rational without Python's int-size limits and stops
at its time limit."""

from __future__ import annotations

import io
import json
import subprocess
import sys
import time
import warnings
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest
import sympy as sp
from helpers import examples
from hypothesis import given, settings
from hypothesis import strategies as st
from sympy.polys.multivariate_resultants import DixonResultant

import resection
from resection import _validation, cli, n_point, rotations
from resection.pose import Pose

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = ROOT / "tests" / "data" / "eliminate_example.json"

IMAGE = np.array([[0.1, 0.2], [-0.3, 0.1], [0.2, -0.25]])
OBJECTS = np.array([[1.0, 2.0, -5.0], [0.0, 1.0, -6.0], [2.0, 0.5, -5.5]])
# six points seen from a known pose (written here: R = R_X(0.1) R_Y(−0.2) R_Z(0.3))
_R6 = rotations.opk_to_matrix([0.1, -0.2, 0.3])
_C6 = np.array([1.0, -2.0, 10.0])
IMAGE6 = np.array([[0.1, 0.2], [-0.3, 0.1], [0.2, -0.25], [0.05, 0.3], [-0.2, -0.2], [0.3, 0.0]])
LAM6 = np.array([5.0, 6.0, 5.5, 7.0, 6.5, 5.2])
OBJECTS6 = _C6 + LAM6[:, None] * (np.column_stack([IMAGE6, -np.ones(6)]) @ _R6.T)


def _finite(poses) -> bool:
    return all(
        np.isfinite(p.rotation).all()
        and np.isfinite(p.centre).all()
        and np.isfinite(p.scales).all()
        for p in poses
    )


# ------------------------------------------------------------- non-finite poses are refused


@pytest.mark.parametrize("backend", ["compiled", "numpy"])
@pytest.mark.parametrize(
    ("image", "objects", "z", "name"),
    [
        (IMAGE, OBJECTS * 1e307, 1.0, "object_points"),  # the centre would overflow
        (IMAGE * 1e-13, OBJECTS * 1e295, 1e-13, "camera_constant"),  # λ would overflow
        (IMAGE, OBJECTS * 1e300, 1e-10, "camera_constant"),  # the solvers' unit of λ
        (IMAGE * 1e-305, OBJECTS, 1e-310, "camera_constant"),  # z subnormal
    ],
)
def test_unrepresentable_pose_is_refused(backend, image, objects, z, name) -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # (the numpy driver may warn of its overflow)
        with pytest.raises(ValueError, match=f"^{name}: "):
            resection.p3p(image, objects, z, backend=backend)
        res = resection.p3p_batch(
            np.stack([image, IMAGE]), np.stack([objects, OBJECTS]), [z, 1.0], backend=backend
        )
    assert res.count[0] == 0 and res.count[1] == len(resection.p3p(IMAGE, OBJECTS, 1.0))
    assert np.isfinite(res.centre).all() and np.isfinite(res.scales).all()
    assert not res.valid[0].any() and (res.centre[0] == 0).all()


@pytest.mark.parametrize("backend", ["compiled", "numpy"])
def test_representable_extremes_are_solved(backend) -> None:
    # a similarity of the reference problem at 1e306 (centre and λ near but inside float64),
    # and the camera constant at 1e±300 with the image scaled alike (the same rays)
    ref = resection.p3p(IMAGE, OBJECTS, 1.0, backend=backend)
    for image, objects, z, s_c, s_l in [
        (IMAGE, OBJECTS * 1e306, 1.0, 1e306, 1e306),
        (IMAGE * 1e300, OBJECTS, 1e300, 1.0, 1e-300),
        (IMAGE * 1e-300, OBJECTS, 1e-300, 1.0, 1e300),
    ]:
        got = resection.p3p(image, objects, z, backend=backend)
        assert len(got) == len(ref) >= 1 and _finite(got)
        for p, r in zip(got, ref, strict=True):
            assert np.allclose(p.centre / s_c, r.centre, rtol=1e-9, atol=1e-9)
            assert np.allclose(np.array(p.scales) / s_l, r.scales, rtol=1e-9)


_EXPONENT = st.integers(-320, 307)


@settings(deadline=None, max_examples=examples(150), derandomize=True, database=None)
@given(
    st.tuples(_EXPONENT, _EXPONENT, _EXPONENT),
    st.floats(-1e3, 1e3),
    st.integers(0, 2**32 - 1),
)
@pytest.mark.slow
def test_p3p_and_p3p_batch_agree_on_any_spread(exps, shift, seed) -> None:
    """Object size, camera constant and image size over the whole float range: p3p returns
    finite poses or raises a ValueError naming an argument; p3p_batch returns the same number
    of finite solutions, or none where p3p raised."""
    rng = np.random.default_rng(seed)
    s_obj, s_z, s_img = (10.0**e for e in exps)
    image = rng.uniform(-1, 1, (3, 2)) * s_img
    z = s_z
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # (subnormal inputs: numpy may warn on the way)
        objects = (rng.uniform(-1, 1, (3, 3)) + shift) * s_obj
    if not np.isfinite(objects).all():  # (the spread overflowed here): refused by both
        for solve, args in (
            (resection.p3p, (image, objects)),
            (resection.p3p_batch, (image[None], objects[None])),
        ):
            with pytest.raises(ValueError, match=r"^object_points: contains non-finite"):
                solve(*args, z)
        return
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # (subnormal inputs: numpy may warn on the way)
        try:
            poses = resection.p3p(image, objects, z)
        except ValueError as exc:
            assert str(exc).split(":")[0] in {"image_points", "object_points", "camera_constant"}
            poses = None
        batch = resection.p3p_batch(image[None], objects[None], z)
    assert np.isfinite(batch.centre).all() and np.isfinite(batch.scales).all()
    if poses is None:
        assert batch.count[0] == 0
    else:
        assert _finite(poses) and batch.count[0] == len(poses)
        assert all(np.isfinite(p.condition) for p in poses)


@pytest.mark.parametrize("z", [1e300, 1e-300, 2.0**-1000])
def test_resect_does_not_depend_on_the_image_unit(z: float) -> None:
    """The same photograph in other image units: the same pose and covariance of
    (X0, ω, φ, κ) (independent of the unit), λ and residuals in the new unit; finite."""
    ref = resection.resect(IMAGE6 + [[1e-4, 0]] * 6, OBJECTS6, 1.0)
    got = resection.resect((IMAGE6 + [[1e-4, 0]] * 6) * z, OBJECTS6, z)
    assert np.allclose(got.centre, ref.centre, atol=1e-12)
    assert np.allclose(got.rotation, ref.rotation, atol=1e-12)
    assert np.isfinite(got.covariance).all()
    assert np.allclose(got.covariance, ref.covariance, rtol=1e-6, atol=1e-30)
    assert np.allclose(np.array(got.scales) * z, ref.scales, rtol=1e-9)
    assert np.allclose(got.residuals / z, ref.residuals, rtol=1e-6, atol=1e-18)
    assert got.sigma0 / z == pytest.approx(ref.sigma0, rel=1e-6)


def test_resect_refuses_an_unrepresentable_pose() -> None:
    with pytest.raises(ValueError, match=r"^camera_constant: "):
        # (the image unit is brought to z ≈ 1 first; λ = 1e140 m / 1e-200 mm does not fit)
        resection.resect(IMAGE6 * 1e-200, OBJECTS6 * 1e140, 1e-200)


# ------------------------------------------------------------------ argument validation

HUGE_INT = 10**400
HUGE_FRACTION = Fraction(10**400, 3)


@pytest.mark.parametrize(
    ("call", "name"),
    [
        (lambda: resection.p3p(IMAGE, OBJECTS, HUGE_INT), "camera_constant"),
        (lambda: resection.p3p([[HUGE_FRACTION, 0], [0, 1], [1, 0]], OBJECTS, 1.0), "image_points"),
        (
            lambda: resection.p3p_batch(
                IMAGE[None], [[[Fraction(v) * HUGE_INT for v in o] for o in OBJECTS]], 1.0
            ),
            "object_points",
        ),
        (lambda: resection.resect(IMAGE6, OBJECTS6, HUGE_FRACTION), "camera_constant"),
        (
            lambda: resection.resect(IMAGE6, OBJECTS6, 1.0, ransac=True, threshold=HUGE_INT),
            "threshold",
        ),
        (lambda: Pose.from_opencv([HUGE_INT, 0, 0], [0, 0, 0]), "rvec"),
        (lambda: Pose.from_opencv([0, 0, 0], [HUGE_FRACTION, 0, 0]), "tvec"),
        (lambda: Pose.from_opencv([1.5e308, 1.5e308, 1e308], [0, 0, 0]), "rvec"),
        (
            lambda: resection.p3p(
                np.ma.masked_array(IMAGE, [[1, 0], [0, 0], [0, 0]]), OBJECTS, 1.0
            ),
            "image_points",
        ),
        (lambda: resection.resect(IMAGE6, np.ma.masked_array(OBJECTS6), 1.0), "object_points"),
        (lambda: resection.p3p(IMAGE, OBJECTS, True), "camera_constant"),
        (lambda: resection.p3p(IMAGE, OBJECTS, "1.0"), "camera_constant"),
        (lambda: resection.p3p(IMAGE, OBJECTS, None), "camera_constant"),
        (lambda: resection.p3p_batch(IMAGE[None], OBJECTS[None], [True]), "camera_constant"),
        (lambda: resection.resect(IMAGE6, OBJECTS6, 1.0, ransac="no"), "ransac"),
        (lambda: resection.resect(IMAGE6, OBJECTS6, 1.0, refine_pose=1), "refine_pose"),
        (
            lambda: resection.resect(IMAGE6, OBJECTS6, 1.0, ransac=True, ransac_iterations=10**9),
            "ransac_iterations",
        ),
        (
            lambda: resection.resect(IMAGE6, OBJECTS6, 1.0, ransac=True, ransac_iterations=3e5),
            "ransac_iterations",
        ),
        (lambda: resection.p3p_batch(IMAGE[None], OBJECTS[None], 1.0, threads=2000), "threads"),
        (lambda: rotations.rotation_vector_to_matrix([1.5e308, -1.5e308, 1e308]), "vector"),
        (lambda: rotations.quaternion_to_matrix(np.ma.masked_array([1.0, 0, 0, 0])), "quaternion"),
    ],
)
def test_bad_arguments_name_themselves(call, name: str) -> None:
    with pytest.raises(ValueError, match=f"^{name}:? "):
        call()


def test_caps_are_what_is_documented() -> None:
    # the largest accepted values still run
    assert (
        resection.p3p_batch(IMAGE[None], OBJECTS[None], 1.0, threads=_validation.MAX_THREADS).count[
            0
        ]
        >= 1
    )
    # draws are scored one chunk at a time: the memory caps the points, not the draws
    chunk = n_point.CHUNK
    most = _validation.MAX_RANSAC_ERRORS // (4 * chunk)
    top = _validation.MAX_RANSAC_ITERATIONS
    for n in (6, 67_109, 1_000_000, most):  # 67,109 points were refused at the default 1000
        assert _validation.ransac_draws(top, n, chunk) == top
    with pytest.raises(ValueError, match=rf"^image_points: RANSAC over {most + 1} points .* "
                                         rf"at most {most} points"):  # fmt: skip
        _validation.ransac_draws(1000, most + 1, chunk)
    assert _validation.ransac_draws(1, most * chunk, chunk) == 1  # one draw holds 4 poses
    with pytest.raises(ValueError, match=r"^ransac_iterations: at most 1000000, not 1000001"):
        _validation.ransac_draws(top + 1, 6, chunk)
    # a Python int or Fraction within the float range is a number like any other
    assert len(resection.p3p(IMAGE, OBJECTS, Fraction(1))) == len(resection.p3p(IMAGE, OBJECTS, 1))
    assert resection.resect(IMAGE6, OBJECTS6, 1, ransac=True, threshold=Fraction(1, 100)).converged


# ------------------------------------------------------------------------ solve command


def run(argv: list[str], stdin: bytes | None = None) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    stream = None if stdin is None else io.TextIOWrapper(io.BytesIO(stdin), encoding="utf-8")
    code = cli.main(argv, stdout=out, stderr=err, stdin=stream)
    return code, out.getvalue(), err.getvalue()


def _rows(ids=("A", "B", "C"), image=IMAGE, objects=OBJECTS) -> list[str]:
    return [
        f"{pid} {float(x)!r} {float(y)!r} {' '.join(map(repr, map(float, o)))}"
        for pid, (x, y), o in zip(ids, image, objects, strict=True)
    ]


def _write(tmp_path: Path, data: bytes, name: str = "p.txt") -> str:
    path = tmp_path / name
    path.write_bytes(data)
    return str(path)


def _one_error(code: int, out: str, err: str, start: str) -> None:
    assert code == 2 and out == ""
    assert err.startswith(start), err
    assert err.count("\n") == 1 and "Traceback" not in err


def test_line_numbers_are_an_editors(tmp_path: Path) -> None:
    good = _rows()
    # \v, \f, \x1c, \x85 and U+2028 are whitespace inside a line, not line breaks; \r and
    # \r\n are line breaks: the bad point is on line 4 as an editor shows it
    text = (
        f"{good[0]}\r\n{good[1].replace(' ', chr(11), 1)}\r"
        f"# camera_constant: 1\u2028\x85\n Z 1 2 3\n{good[2]}"
    )
    code, out, err = run(["solve", _write(tmp_path, text.encode())])
    _one_error(code, out, err, f"error: {tmp_path / 'p.txt'}:4: expected 6 fields")


def test_bom_trailing_directive_comment_and_negative_options(tmp_path: Path) -> None:
    plain = "\n".join(_rows()).encode()
    ref = json.loads(
        run(["solve", _write(tmp_path, plain, "a"), "--json", "--camera-constant", "1"])[1]
    )
    fancy = (
        b"\xef\xbb\xbf# camera_constant: 1   # mm\n# principal_point: -1e-3 0 # pp\n"
        + "\n".join(_rows(image=IMAGE + np.array([-1e-3, 0]))).encode()
    )
    code, out, err = run(["solve", _write(tmp_path, fancy, "b"), "--json"])
    assert code == 0, err
    doc = json.loads(out)
    assert doc["camera_constant"] == 1 and doc["principal_point"] == [-1e-3, 0]
    code, out, err = run(
        [
            "solve",
            _write(tmp_path, plain, "a"),
            "--json",
            "--principal-point",
            "-1e-3",
            "-0",
            "--camera-constant",
            "1",
        ]
    )
    assert code == 0, err
    assert json.loads(out)["principal_point"] == [-1e-3, 0]
    assert len(doc["solutions"]) == len(ref["solutions"])
    for s, r in zip(doc["solutions"], ref["solutions"], strict=True):
        assert np.allclose(s["centre"], r["centre"], rtol=1e-12)


def test_empty_file_and_bare_bom(tmp_path: Path) -> None:
    for data in (b"", b"\xef\xbb\xbf"):
        path = _write(tmp_path, data)
        code, out, err = run(["solve", path, "--camera-constant", "1"])
        _one_error(code, out, err, f"error: {path}: empty file: no points")


def test_control_and_bidirectional_characters_in_ids_are_escaped(tmp_path: Path) -> None:
    ids = ("A\x1b[31m", "B\u202e", "C\x07")
    path = _write(tmp_path, "\n".join(_rows(ids)).encode())
    code, out, err = run(["solve", path, "--camera-constant", "1"])
    assert code == 0, err
    assert "\x1b" not in out and "\u202e" not in out and "\x07" not in out
    assert "A\\x1b[31m:" in out and "B\\u202e:" in out
    code, out, _ = run(["solve", path, "--camera-constant", "1", "--json"])
    assert json.loads(out)["ids"] == list(ids) and out.isascii()
    dup = _write(tmp_path, "\n".join([*_rows(ids), "\x1b 1 2 3 4 5", "\x1b 1 2 3 4 5"]).encode())
    code, out, err = run(["solve", dup, "--camera-constant", "1"])
    _one_error(code, out, err, f"error: {dup}:5: duplicate point id '\\x1b'")


def test_not_utf8_names_the_line(tmp_path: Path) -> None:
    path = _write(tmp_path, ("\n".join(_rows()) + "\nD 1 2 3 4 \xff").encode("latin-1"))
    code, out, err = run(["solve", path, "--camera-constant", "1"])
    _one_error(code, out, err, f"error: {path}:4: not UTF-8 text (byte 0xff at column 11)")
    code, out, err = run(["solve", "-", "--camera-constant", "1"], stdin=b"A \xfe\n")
    _one_error(code, out, err, "error: <stdin>:1: not UTF-8 text")


def test_input_size_is_bounded(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(cli, "MAX_INPUT_BYTES", 1000)
    path = _write(tmp_path, b"# " + b"x" * 2000)
    code, out, err = run(["solve", path, "--camera-constant", "1"])
    _one_error(code, out, err, f"error: {path}: larger than the input limit of 1000 bytes")
    monkeypatch.setattr(cli, "MAX_POINTS", 3)
    path = _write(tmp_path, "\n".join([*_rows(), "D 1 2 3 4 5"]).encode())
    code, out, err = run(["solve", path, "--camera-constant", "1"])
    _one_error(code, out, err, f"error: {path}:4: more than 3 points")


def _module(args: list[str], **kwargs) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "resection", *args],
        capture_output=True,
        check=False,
        timeout=120,
        **kwargs,
    )


@pytest.mark.skipif(not Path("/dev/zero").exists(), reason="no /dev/zero here")
@pytest.mark.slow
def test_endless_input_ends_promptly() -> None:
    res = _module(["solve", "/dev/zero", "--camera-constant", "1"])
    assert res.returncode == 2 and res.stdout == b""
    limit = cli.MAX_INPUT_BYTES
    assert (
        res.stderr == f"error: /dev/zero: larger than the input limit of {limit} bytes\n".encode()
    )
    endless = subprocess.Popen(
        [sys.executable, "-c", "import sys\nwhile True: sys.stdout.write('A 1 2 3 4 5\\n' * 1000)"],
        stdout=subprocess.PIPE,
    )
    try:
        res = _module(["solve", "-", "--camera-constant", "1"], stdin=endless.stdout)
    finally:
        endless.kill()
        endless.wait()
    assert res.returncode == 2
    assert res.stderr == f"error: <stdin>: larger than the input limit of {limit} bytes\n".encode()


@pytest.mark.slow
def test_closed_and_binary_standard_input() -> None:
    res = _module(
        ["solve", "-", "--camera-constant", "1"], stdin=subprocess.DEVNULL, close_fds=True
    )
    assert (
        res.returncode == 2
        and res.stderr == b"error: <stdin>: empty file: no points (at least 3 are needed)\n"
    )
    closed = subprocess.run(
        [
            sys.executable,
            "-c",
            "import sys, runpy; sys.stdin.close(); sys.argv = ['x', 'solve', '-', "
            "'--camera-constant', '1']; runpy.run_module('resection', run_name='__main__')",
        ],
        capture_output=True,
        check=False,
        timeout=120,
    )
    assert closed.returncode == 2 and closed.stderr == b"error: <stdin>: standard input is closed\n"
    res = _module(["solve", "-", "--camera-constant", "1"], input=b"\x80\x81\n")
    assert (
        res.returncode == 2
        and res.stderr == b"error: <stdin>:1: not UTF-8 text (byte 0x80 at column 1)\n"
    )


@pytest.mark.slow
def test_unrepresentable_pose_is_one_error_line_and_no_warning(tmp_path: Path) -> None:
    path = _write(tmp_path, "\n".join(_rows(objects=OBJECTS * 1e307)).encode())
    for extra in ([], ["--json"]):
        res = _module(["solve", path, "--camera-constant", "1", *extra])
        assert res.returncode == 2 and res.stdout == b""
        assert res.stderr.startswith(f"error: {path}: cannot solve: object_points: ".encode())
        assert res.stderr.count(b"\n") == 1
    # near the limit but representable: solved, and numpy's RuntimeWarnings stay inside
    path = _write(tmp_path, "\n".join(_rows(objects=OBJECTS * 1e306)).encode())
    res = _module(
        ["solve", path, "--camera-constant", "1", "--json"],
        env={"PYTHONWARNINGS": "always", **_env()},
    )
    assert res.returncode == 0 and res.stderr == b""
    assert all(np.isfinite(s["centre"]).all() for s in json.loads(res.stdout)["solutions"])


def _env() -> dict[str, str]:
    import os

    return dict(os.environ)


def test_usage_errors_are_one_line() -> None:
    for argv in (
        [],
        ["solve"],
        ["solve", "f", "--camera-constant", "abc"],
        ["solve", "f", "--bogus"],
    ):
        code, out, err = run(argv)
        assert code == 2 and out == "" and err.count("\n") == 1 and err.startswith("error: ")
        assert "usage: python -m resection" in err


def _independent_standard_deviations(res, image, objects, z) -> np.ndarray:
    """σ0 √diag((AᵀA)⁻¹) with A by central differences of eq. 1's projection (written here,
    not the generated kernel), ω-φ-κ through rotations.opk_to_matrix."""

    def project(p):
        r = rotations.opk_to_matrix(p[3:])
        u = (objects - p[:3]) @ r
        return (-z * u[:, :2] / u[:, 2:]).reshape(-1)

    p0 = np.concatenate([res.centre, res.opk])
    a = np.empty((2 * len(objects), 6))
    for k in range(6):
        h = 1e-6 * (1.0 if k < 3 else 1e-1)
        e = np.zeros(6)
        e[k] = h
        a[:, k] = (project(p0 + e) - project(p0 - e)) / (2 * h)
    v = image.reshape(-1) - project(p0)
    sigma0 = np.sqrt(v @ v / (a.shape[0] - 6))
    return sigma0 * np.sqrt(np.diag(np.linalg.inv(a.T @ a)))


def test_standard_deviations_of_the_parameters(tmp_path: Path) -> None:
    rng = np.random.default_rng(5)
    image = IMAGE6 + rng.normal(0, 1e-4, IMAGE6.shape)
    path = _write(tmp_path, "\n".join(_rows([f"P{i}" for i in range(6)], image, OBJECTS6)).encode())
    code, out, err = run(["solve", path, "--camera-constant", "1", "--json"])
    assert code == 0, err
    sol = json.loads(out)["solutions"][0]
    res = resection.resect(image, OBJECTS6, 1.0)
    want = _independent_standard_deviations(res, image, OBJECTS6, 1.0)
    got = np.array(
        sol["standard_deviations"]["centre"]
        + list(np.radians(sol["standard_deviations"]["opk_degrees"]))
    )
    assert np.allclose(got, want, rtol=1e-4)
    code, out, _ = run(["solve", path, "--camera-constant", "1"])
    line = next(t for t in out.splitlines() if t.strip().startswith("σ X0 Y0 Z0"))
    assert np.allclose([float(v) for v in line.split()[4:]], want[:3], rtol=1e-4)
    line = next(t for t in out.splitlines() if t.strip().startswith("σ ω φ κ"))
    assert np.allclose(np.radians([float(v) for v in line.split()[5:]]), want[3:], rtol=1e-4)


# -------------------------------------------------------------------- eliminate command


def _points_file(tmp_path: Path, text: str) -> str:
    path = tmp_path / "points.json"
    path.write_text(text)
    return str(path)


def _example_with(**changes) -> str:
    data = json.loads(EXAMPLE.read_text())
    data.update(changes)
    return json.dumps(data)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        (_example_with(camera_constant="1" * 5000), "is too large (limit 10^100)"),
        (_example_with(camera_constant="1" + "0" * 101), "is too large (limit 10^100)"),
        (_example_with(camera_constant="1e99999999"), "is too large (limit 10^100)"),
        (_example_with(camera_constant="1e-101"), "is too large (limit 10^100)"),
        (_example_with(camera_constant="1/" + "7" * 5000), "is too large (limit 10^100)"),
        (_example_with(camera_constant="151/-4"), "camera_constant: must be positive, got -151/4"),
        (_example_with(camera_constant="1/0"), "zero denominator"),
        (_example_with(camera_constant="1.5.2"), "expected a number"),
        (EXAMPLE.read_text().replace('"151/4"', "1" * 5000), "is too large (limit 10^100)"),
        (EXAMPLE.read_text().replace('"151/4"', "1e999"), "JSON float 1e999 is not exact"),
        ("[" * 100_000 + "]" * 100_000, "JSON nested deeper than 20 levels"),
        ('{"a": "' + "[" * 100 + '"}', "missing key(s)"),  # brackets in a string do not nest
    ],
)
def test_eliminate_input_errors_are_one_line(
    tmp_path: Path, capsys, text: str, message: str
) -> None:
    from derivations import eliminate_cli

    code = eliminate_cli.main(["--method", "dixon", "--points", _points_file(tmp_path, text)])
    err = capsys.readouterr().err
    assert code == 2 and err.startswith("error: ") and err.count("\n") == 1
    assert message in err


def test_eliminate_reads_every_spelling_of_a_rational_exactly(tmp_path: Path) -> None:
    from derivations import eliminate_cli

    plain = eliminate_cli.read_points(str(EXAMPLE))
    spelled = json.loads(EXAMPLE.read_text())
    spelled["camera_constant"] = "37.75" + "0" * 5000  # = 151/4
    spelled["image"][0][0] = "-69/-4"  # = 69/4
    spelled["image"][0][1] = "131/-8"  # = -131/8
    spelled["object"][1][2] = "-00000130.000e0"
    assert (
        eliminate_cli.read_points(_points_file(tmp_path, "\ufeff" + json.dumps(spelled))) == plain
    )


def test_eliminate_size_limit_and_time_limit(tmp_path: Path, capsys, monkeypatch) -> None:
    from derivations import eliminate_cli

    big = _points_file(tmp_path, " " * (eliminate_cli.MAX_BYTES + 1))
    assert eliminate_cli.main(["--method", "dixon", "--points", big]) == 2
    assert "larger than the input limit" in capsys.readouterr().err
    if Path("/dev/zero").exists():
        assert eliminate_cli.main(["--method", "dixon", "--points", "/dev/zero"]) == 2
        assert "larger than the input limit" in capsys.readouterr().err
    # an elimination that cannot finish in time (a real one may come back from sympy's caches
    # within the limit)
    from derivations.elimination import eliminant

    monkeypatch.setattr(eliminant, "instance_eliminant", lambda method, values: time.sleep(30))
    code = eliminate_cli.main(
        ["--method", "groebner", "--points", str(EXAMPLE), "--time-limit", "0.001"]
    )
    err = capsys.readouterr().err
    assert code == 2 and err == (
        f"error: {EXAMPLE}: --method groebner found no eliminant within 0.001 s (--time-limit)\n"
    )


@pytest.mark.slow
def test_dixon_matrix_is_sympys() -> None:
    """The Dixon matrix built by exact polynomial division equals sympy's DixonResultant's
    (its factor()-based construction) on the example instance."""
    from derivations import eliminate_cli
    from derivations.elimination import resultants, systems

    values = systems.instance_values(*eliminate_cli.read_points(str(EXAMPLE)))
    system = systems.instance_system(values)
    lams = systems.LAMBDAS
    ref = DixonResultant(list(system), [lams[1], lams[2]])
    want = ref.delete_zero_rows_and_columns(ref.get_dixon_matrix(ref.get_dixon_polynomial()))
    got = resultants.dixon_matrix(system, lams)
    assert got.shape == want.shape and sp.simplify(got - want) == sp.zeros(*want.shape)


# ------------------------------------------------------------------ the silent limit made loud


def _near_centre_problem(lam3: float):
    c = np.array([1.0, 2.0, 10.0])
    lam = np.array([5.0, 6.0, lam3])
    return IMAGE, c + lam[:, None] * (np.column_stack([IMAGE, -np.ones(3)]) @ _R6.T), c


@pytest.mark.parametrize("backend", ["compiled", "numpy"])
def test_pose_with_a_point_at_the_centre_is_reported(backend) -> None:
    # λ3/λmax = 1.7e-10 < MIN_SCALE_RATIO: the true pose (centre c) is dropped, with a warning
    image, objects, c = _near_centre_problem(1e-9)
    with pytest.warns(_validation.PointAtCentreWarning, match="point 3 within MIN_SCALE_RATIO"):
        poses = resection.p3p(image, objects, 1.0, backend=backend)
    assert all(np.linalg.norm(p.centre - c) > 1e-3 for p in poses)
    # λ3/λmax = 1.7e-4: returned, and no warning
    image, objects, c = _near_centre_problem(1e-3)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        poses = resection.p3p(image, objects, 1.0, backend=backend)
    assert any(np.linalg.norm(p.centre - c) < 1e-9 for p in poses)


def _near_centre_batch(rng: np.random.Generator, n: int, ratio_exponent: float):
    """n random poses, point k = n mod 3 at λ_k = 10^ratio_exponent · λ_max."""
    rot = np.linalg.qr(rng.normal(size=(n, 3, 3)))[0]
    image = rng.uniform(-0.4, 0.4, (n, 3, 2))
    lam = rng.uniform(2.0, 10.0, (n, 3))
    k = np.arange(n) % 3
    lam[np.arange(n), k] = 10.0**ratio_exponent * lam.max(axis=1)
    rays = np.concatenate([image, -np.ones((n, 3, 1))], axis=-1)
    centre = rng.uniform(-5.0, 5.0, (n, 3))
    objects = centre[:, None, :] + lam[..., None] * np.einsum("nij,nkj->nki", rot, rays)
    return image, objects, centre, k


@pytest.mark.parametrize("backend", ["compiled", "numpy"])
def test_batch_reports_each_pose_with_a_point_at_the_centre(backend) -> None:
    # below MIN_SCALE_RATIO the true pose is dropped and flagged, for the point it concerns;
    # well above it the pose is returned and nothing is flagged
    rng = np.random.default_rng(11)
    image, objects, centre, k = _near_centre_batch(rng, 60, -9.5)
    res = resection.p3p_batch(image, objects, 1.0, backend=backend)
    assert res.point_at_centre.shape == (60, 3)
    assert (res.point_at_centre == (np.arange(3) == k[:, None])).all()
    gap = np.linalg.norm(res.centre - centre[:, None, :], axis=-1)
    assert not (res.valid & (gap < 1e-6)).any()
    image, objects, centre, k = _near_centre_batch(rng, 60, -3.0)
    res = resection.p3p_batch(image, objects, 1.0, backend=backend)
    assert not res.point_at_centre.any()
    gap = np.linalg.norm(res.centre - centre[:, None, :], axis=-1)
    assert (res.valid & (gap < 1e-6 * np.abs(objects).max())).any(axis=1).all()


def test_batch_and_single_report_the_same_dropped_poses() -> None:
    rng = np.random.default_rng(12)
    image, objects, _, _ = _near_centre_batch(rng, 30, -8.0)
    flags = resection.p3p_batch(image, objects, 1.0).point_at_centre
    for n in range(30):
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always", _validation.PointAtCentreWarning)
            resection.p3p(image[n], objects[n], 1.0)
        said = {int(str(w.message).split("point ")[1][0]) - 1 for w in caught}
        assert said == set(np.nonzero(flags[n])[0]), n


def test_ordinary_problems_do_not_warn() -> None:
    rng = np.random.default_rng(3)
    with warnings.catch_warnings():
        warnings.simplefilter("error", _validation.PointAtCentreWarning)
        for _ in range(300):
            image = rng.uniform(-0.5, 0.5, (3, 2))
            lam = rng.uniform(0.1, 10.0, 3)
            objects = lam[:, None] * np.column_stack([image, -np.ones(3)])
            resection.p3p(image, objects, 1.0)
    image = rng.uniform(-0.5, 0.5, (3000, 3, 2))
    lam = rng.uniform(0.1, 10.0, (3000, 3))
    objects = lam[..., None] * np.concatenate([image, -np.ones((3000, 3, 1))], axis=-1)
    assert not resection.p3p_batch(image, objects, 1.0).point_at_centre.any()


def test_cli_prints_the_warning(tmp_path: Path) -> None:
    image, objects, _ = _near_centre_problem(1e-9)
    path = _write(tmp_path, "\n".join(_rows(image=image, objects=objects)).encode())
    code, out, err = run(["solve", path, "--camera-constant", "1"])
    assert code == 0 and "1 solution(s)" in out
    assert err == (
        f"{path}: warning: object_points: a pose with point 3 within MIN_SCALE_RATIO = 1e-07 "
        "of the projection centre exists (λ3/λ_max below it) and is not returned\n"
    )
