"""The command line ``python -m resection solve``: worked examples against their known true pose,
the JSON schema, file format (comments, commas, directives, overrides, stdin), and every
malformed-input message (file and line named, exit status 2, no traceback); exit 1 when no
valid solution exists."""

from __future__ import annotations

import dataclasses
import importlib.util
import io
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from helpers import examples
from hypothesis import given, settings
from hypothesis import strategies as st

from resection import cli, rotations

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"


def _truth():
    spec = importlib.util.spec_from_file_location("make_examples", EXAMPLES / "make_examples.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


TRUTH = _truth()


def run(argv: list[str], stdin: str = "") -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    code = cli.main(argv, stdout=out, stderr=err, stdin=io.StringIO(stdin))
    return code, out.getvalue(), err.getvalue()


def write(tmp_path: Path, text: str, name: str = "points.txt") -> str:
    path = tmp_path / name
    path.write_text(text)
    return str(path)


# A well-posed three-point problem from a pose written here (not by the code under test):
# R = R_Z(30°), centre (1, 2, 10), image vectors chosen, object points X = X0 + λ R v.
Z = 2.0
_R = rotations.opk_to_matrix(np.radians([4.0, -3.0, 30.0]))
_C = np.array([1.0, 2.0, 10.0])
_IMG = np.array([[0.3, 0.1], [-0.4, 0.2], [0.1, -0.5], [0.45, 0.42], [-0.2, -0.3]])
_LAM = np.array([4.0, 4.5, 5.0, 4.2, 3.9])
_OBJ = _C + _LAM[:, None] * (np.column_stack([_IMG, np.full(5, -Z)]) @ _R.T)


def num(v: float) -> str:
    return repr(float(v))


def _lines(n: int, sep: str = " ") -> str:
    return "\n".join(
        sep.join([f"Q{i + 1}", *(num(v) for v in (*_IMG[i], *_OBJ[i]))]) for i in range(n)
    )


# ------------------------------------------------------------------------ worked examples


def _check_pose(sol: dict, tol_centre: float, tol_deg: float) -> None:
    assert np.abs(np.array(sol["centre"]) - TRUTH.CENTRE).max() < tol_centre
    assert np.abs(np.array(sol["opk_degrees"]) - TRUTH.OPK_DEGREES).max() < tol_deg


def test_three_point_example_contains_the_true_pose() -> None:
    code, out, err = run(["solve", str(EXAMPLES / "three_points.txt"), "--json"])
    assert code == 0 and err == ""
    doc = json.loads(out)
    assert doc["method"] == "p3p" and doc["points"] == 3 and doc["camera_constant"] == 152.4
    near = [
        s for s in doc["solutions"] if np.linalg.norm(np.array(s["centre"]) - TRUTH.CENTRE) < 1.0
    ]
    assert len(near) == 1
    # image coordinates rounded to 1 nm at scale 1650 m / 152.4 mm: centre within 1 mm
    _check_pose(near[0], 1e-3, 1e-5)
    # every solution reprojects the three points (eq. 1 evaluated here)
    for s in doc["solutions"]:
        r, c = np.array(s["rotation"]), np.array(s["centre"])
        u = (np.array([TRUTH.GROUND[p] for p in doc["ids"]]) - c) @ r
        xy = -152.4 * u[:, :2] / u[:, 2:]
        image = np.array([TRUTH.image_point(TRUTH.GROUND[p]) for p in doc["ids"]])
        assert np.abs(xy - image).max() < 1e-5  # 1 nm rounding of the file's image coordinates
        assert np.all(-u[:, 2] > 0)  # in front of the camera
        assert np.allclose(s["scales"], -u[:, 2] / 152.4, rtol=1e-9)


def test_eight_point_example_recovers_the_true_pose() -> None:
    code, out, err = run(["solve", str(EXAMPLES / "eight_points.txt"), "--json"])
    assert code == 0 and err == ""
    doc = json.loads(out)
    assert doc["method"] == "resect" and len(doc["solutions"]) == 1
    sol = doc["solutions"][0]
    # 1 µm image rounding, 8 points, image scale 1:10⁴: a few mm and 1e-3 degrees
    _check_pose(sol, 0.02, 1e-3)
    assert sol["converged"] is True and sol["iterations"] >= 1
    res = np.array([[r["vx"], r["vy"]] for r in sol["residuals"]])
    assert [r["id"] for r in sol["residuals"]] == [f"P{i}" for i in range(1, 9)]
    assert np.abs(res).max() <= 1e-3  # rounding to 0.5 µm, spread by the fit
    assert sol["sigma0"] == pytest.approx(np.sqrt(np.sum(res**2) / (16 - 6)), rel=1e-12)


def test_example_files_are_what_the_script_writes(tmp_path: Path, monkeypatch) -> None:
    monkeypatch.setattr(TRUTH, "HERE", tmp_path)
    TRUTH.write("three_points.txt", ["P1", "P2", "P3"], 6, "Three-point resection (P3P) example.")
    TRUTH.write("eight_points.txt", list(TRUTH.GROUND), 3, "n-point resection example (8 points).")
    for name in ("three_points.txt", "eight_points.txt"):
        assert (tmp_path / name).read_text() == (EXAMPLES / name).read_text()


def test_table_output() -> None:
    code, out, _ = run(["solve", str(EXAMPLES / "three_points.txt")])
    assert code == 0
    assert out.count("\nsolution ") == 4
    assert "projection centre" in out and "Cayley (a, b, c)" in out and "P1:" in out
    code, out, _ = run(["solve", str(EXAMPLES / "eight_points.txt")])
    assert code == 0
    assert "σ0" in out and "iterations" in out and "converged" in out
    assert sum(line.strip().startswith("P") for line in out.splitlines()) == 8


def test_json_schema(tmp_path: Path) -> None:
    for n in (3, 5):
        path = write(tmp_path, f"# camera_constant: {Z}\n" + _lines(n))
        code, out, _ = run(["solve", path, "--json"])
        assert code == 0
        doc = json.loads(out)
        assert set(doc) == {
            "file",
            "points",
            "ids",
            "camera_constant",
            "principal_point",
            "method",
            "solutions",
        }
        assert doc["ids"] == [f"Q{i + 1}" for i in range(n)]
        keys = {"centre", "opk_degrees", "cayley", "rotation", "scales", "condition"}
        if n > 3:
            keys |= {"residuals", "sigma0", "standard_deviations", "iterations", "converged"}
        for s in doc["solutions"]:
            assert set(s) == keys
            assert len(s["centre"]) == 3 and len(s["opk_degrees"]) == 3 and len(s["cayley"]) == 3
            assert np.array(s["rotation"]).shape == (3, 3) and len(s["scales"]) == n
            assert s["condition"] is None or s["condition"] > 0
        found = [s for s in doc["solutions"] if np.allclose(s["centre"], _C, atol=1e-9)]
        assert len(found) == 1
        assert np.allclose(
            np.radians(found[0]["opk_degrees"]), [np.radians(4), np.radians(-3), np.radians(30)]
        )
        assert np.allclose(found[0]["scales"], _LAM[:n], rtol=1e-9)


def test_half_turn_prints_undefined_cayley(tmp_path: Path) -> None:
    r = rotations.axis_angle_to_matrix([1.0, 0.0, 0.0], np.pi)  # camera looking up
    obj = _C + _LAM[:3, None] * (np.column_stack([_IMG[:3], np.full(3, -Z)]) @ r.T)
    text = "\n".join(
        f"A{i} {num(_IMG[i][0])} {num(_IMG[i][1])} {' '.join(map(num, o))}"
        for i, o in enumerate(obj)
    )
    path = write(tmp_path, text)
    code, out, _ = run(["solve", path, "--camera-constant", str(Z)])
    assert code == 0
    assert "undefined (half turn)" in out
    code, out, _ = run(["solve", path, "--camera-constant", str(Z), "--json"])
    sols = [s for s in json.loads(out)["solutions"] if s["cayley"] is None]
    assert len(sols) == 1 and np.allclose(sols[0]["rotation"], r, atol=1e-12)


# ------------------------------------------------------------------------------ format


def test_commas_comments_directives_and_overrides(tmp_path: Path) -> None:
    plain = write(tmp_path, _lines(3), "plain.txt")
    fancy = write(
        tmp_path,
        "# a comment\n\n  # camera_constant = 99\n"
        + "\n".join(f"{line},   # trailing comment" for line in _lines(3, sep=", ").splitlines())
        + "\n# principal_point: 5 5\n",
        "fancy.txt",
    )
    ref = json.loads(run(["solve", plain, "--json", "--camera-constant", str(Z)])[1])
    got = json.loads(
        run(["solve", fancy, "--json", "--camera-constant", str(Z), "--principal-point", "0", "0"])[
            1
        ]
    )
    assert got["camera_constant"] == Z and got["principal_point"] == [0.0, 0.0]
    assert got["solutions"] == ref["solutions"]


def test_principal_point_is_subtracted(tmp_path: Path) -> None:
    pp = (0.25, -0.125)
    text = f"# camera_constant: {Z}\n# principal_point: {pp[0]} {pp[1]}\n" + "\n".join(
        f"Q{i} {num(_IMG[i][0] + pp[0])} {num(_IMG[i][1] + pp[1])} {' '.join(map(num, _OBJ[i]))}"
        for i in range(3)
    )
    doc = json.loads(run(["solve", write(tmp_path, text), "--json"])[1])
    assert doc["principal_point"] == list(pp)
    assert any(np.allclose(s["centre"], _C, atol=1e-9) for s in doc["solutions"])


def test_standard_input() -> None:
    code, out, _ = run(["solve", "-", "--json"], stdin=f"# camera_constant: {Z}\n" + _lines(4))
    assert code == 0
    doc = json.loads(out)
    assert doc["file"] == "<stdin>" and np.allclose(doc["solutions"][0]["centre"], _C)


# ----------------------------------------------------------------------------- errors

GOOD = _lines(3).splitlines()


@pytest.mark.parametrize(
    ("text", "line", "message"),
    [
        ("\n".join([GOOD[0], "Q2 1 2 3 4", GOOD[2]]), 2, "expected 6 fields"),
        ("\n".join([GOOD[0], GOOD[1], GOOD[2] + " 7"]), 3, "expected 6 fields"),
        ("\n".join([GOOD[0], "Q2 0.1 abc 1 2 3", GOOD[2]]), 2, "y is not a number: 'abc'"),
        ("\n".join([GOOD[0], "Q2 0.1 0.2 1 2 nan", GOOD[2]]), 2, "Z is not finite"),
        ("\n".join([GOOD[0], "Q2 0.1 0.2 inf 2 3", GOOD[2]]), 2, "X is not finite"),
        (
            "\n".join([GOOD[0], GOOD[1], "#", GOOD[0]]),
            4,
            "duplicate point id 'Q1' (first on line 1)",
        ),
        ("\n".join(["# hi", GOOD[0], GOOD[1], ""]), 3, "after 2 point(s); at least 3"),
        ("# camera_constant: -1\n" + _lines(3), 1, "camera_constant must be positive"),
        ("# camera_constant: 0\n" + _lines(3), 1, "camera_constant must be positive"),
        ("# camera_constant: nan\n" + _lines(3), 1, "camera_constant is not finite"),
        ("# camera_constant: 1 2\n" + _lines(3), 1, "camera_constant needs 1 number(s), got 2"),
        ("x\n# camera_constant: 1\n# camera_constant: 1\n", 1, "expected 6 fields"),
        (
            "# camera_constant: 1\n# camera_constant: 1\n" + _lines(3),
            2,
            "camera_constant given twice",
        ),
        ("# principal_point: 1\n" + _lines(3), 1, "principal_point needs 2 number(s), got 1"),
        ("# principal_point: 1 zz\n" + _lines(3), 1, "principal_point is not a number: 'zz'"),
    ],
)
def test_malformed_file_names_file_and_line(tmp_path: Path, text: str, line: int, message: str):
    path = write(tmp_path, text)
    code, out, err = run(["solve", path, "--camera-constant", "2"])
    assert code == 2 and out == ""
    assert err.startswith(f"error: {path}:{line}: ")
    assert message in err
    assert "Traceback" not in err


@pytest.mark.parametrize(
    ("args", "message"),
    [
        ([], "no camera constant: give --camera-constant Z or a line '# camera_constant: Z'"),
        (["--camera-constant", "0"], "--camera-constant: must be finite and positive"),
        (["--camera-constant", "-3"], "--camera-constant: must be finite and positive"),
        (["--camera-constant", "inf"], "--camera-constant: must be finite and positive"),
        (
            ["--camera-constant", "2", "--principal-point", "nan", "0"],
            "--principal-point: must be finite",
        ),
    ],
)
def test_bad_options(tmp_path: Path, args: list[str], message: str) -> None:
    path = write(tmp_path, _lines(3))
    code, out, err = run(["solve", path, *args])
    assert code == 2 and out == "" and message in err


def test_unreadable_file(tmp_path: Path) -> None:
    missing = str(tmp_path / "missing.txt")
    code, _, err = run(["solve", missing, "--camera-constant", "1"])
    assert code == 2 and err.startswith(f"error: {missing}: cannot read")
    binary = tmp_path / "binary.txt"
    binary.write_bytes(b"\xff\xfe\x00 garbage")
    code, _, err = run(["solve", str(binary), "--camera-constant", "1"])
    assert code == 2 and err == f"error: {binary}:1: not UTF-8 text (byte 0xff at column 1)\n"


def test_usage_errors_exit_2(capsys) -> None:
    assert cli.main([]) == 2
    assert cli.main(["solve"]) == 2
    assert cli.main(["solve", "f", "--camera-constant", "abc"]) == 2
    assert cli.main(["frobnicate"]) == 2
    err = capsys.readouterr().err
    assert "usage" in err
    # one line per failure, each "error: ..."
    assert all(line.startswith("error: ") for line in err.splitlines())
    assert len(err.splitlines()) == 4


@pytest.mark.parametrize("n", [3, 5])
def test_degenerate_geometry_is_a_solver_value_error(tmp_path: Path, n: int) -> None:
    text = "\n".join(f"C{i} {0.1 * i} {0.05 * i**2} {i} {2 * i} {3 * i}" for i in range(n))
    path = write(tmp_path, text)
    code, out, err = run(["solve", path, "--camera-constant", "1"])
    assert code == 2 and out == ""
    assert err.startswith(f"error: {path}: cannot solve: object_points: ")
    assert "collinear" in err


def test_no_valid_solution_exits_1(tmp_path: Path) -> None:
    # Three mutually orthogonal rays (image points at radius √2·z, 120° apart): eq. 12 becomes
    # linear in λ², λ1² = (d12² + d13² − d23²)/2, negative for a triangle obtuse at point 1,
    # so no real solution exists at all.
    rows = []
    obj = [(0.0, 0.0, 0.0), (1.0, 0.0, 0.0), (-0.5, 1.0, 0.0)]
    for k, o in enumerate(obj):
        t = 2 * np.pi * k / 3
        rows.append(
            f"O{k} {num(np.sqrt(2) * np.cos(t))} {num(np.sqrt(2) * np.sin(t))} {o[0]} {o[1]} {o[2]}"
        )
    path = write(tmp_path, "\n".join(rows))
    code, out, err = run(["solve", path, "--camera-constant", "1"])
    assert code == 1
    assert "0 solution(s)" in out
    assert (
        err == f"{path}: no valid solution: no pose puts all three points in front of the camera\n"
    )
    code, out, _ = run(["solve", path, "--camera-constant", "1", "--json"])
    assert code == 1 and json.loads(out)["solutions"] == []


@pytest.mark.slow
def test_module_entry_point() -> None:
    ok = subprocess.run(
        [sys.executable, "-m", "resection", "solve", str(EXAMPLES / "eight_points.txt")],
        capture_output=True,
        text=True,
        check=False,
    )
    assert ok.returncode == 0 and "n-point resection" in ok.stdout
    bad = subprocess.run(
        [sys.executable, "-m", "resection", "solve", "-", "--camera-constant", "1"],
        input="A 1 2 3\n",
        capture_output=True,
        text=True,
        check=False,
    )
    assert bad.returncode == 2
    assert bad.stderr == "error: <stdin>:1: expected 6 fields (id x y X Y Z), got 4\n"


def test_not_converged_exits_1(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    real = cli.resect

    def stalled(*args, **kwargs):
        res = real(*args, **kwargs)
        return dataclasses.replace(res, converged=False, iterations=20)

    monkeypatch.setattr(cli, "resect", stalled)
    path = write(tmp_path, f"# camera_constant: {Z}\n" + _lines(5))
    code, out, err = run(["solve", path, "--json"])
    assert code == 1
    assert json.loads(out)["solutions"][0]["converged"] is False
    assert err == f"{path}: no valid solution: the refinement did not converge in 20 iterations\n"
    code, out, _ = run(["solve", path])
    assert code == 1 and "NOT converged" in out


_TOKENS = st.sampled_from(
    ["P1", "P1", "Q", "0.1", "-0.3", "2", "1e300", "-1e-300", "nan", "inf", "x", "#", ",", "",
     "# camera_constant: 2", "# principal_point: 0 0", "# camera_constant: -1", "0", "5"]
)  # fmt: skip


_NUMBERS = st.sampled_from(["0.1", "-0.3", "0.25", "2", "-5", "7", "0", "-1e-300", "3e5"])
_POINT = st.tuples(st.text("ABCDEFGHJK", min_size=1, max_size=3), *[_NUMBERS] * 5).map(" ".join)


@settings(deadline=None, max_examples=examples(400), derandomize=True, database=None)
@given(
    st.lists(
        st.integers(0, 7).flatmap(  # weighted: most lines are points, so files reach the solver
            lambda k: (
                st.sampled_from(GOOD)
                if k == 0
                else st.lists(_TOKENS, min_size=0, max_size=8).map(" ".join)
                if k == 1
                else _POINT
            )
        ),
        max_size=8,
    )
)
@pytest.mark.slow
def test_any_text_gives_a_status_never_a_traceback(lines: list[str]) -> None:
    code, out, err = run(["solve", "-", "--json", "--camera-constant", "2"], stdin="\n".join(lines))
    assert code in (0, 1, 2)
    if code == 2:
        assert out == "" and err.startswith("error: <stdin>")
    else:
        json.loads(out)  # valid JSON, no NaN


def test_scale_factors_beyond_the_float_range_are_refused(tmp_path: Path) -> None:
    # objects 1e300 away seen with z = 1e-10: λ = distance / |v| would overflow float64, so
    # the input is refused (the spread rule) instead of printing λ = inf
    rows = "\n".join(
        f"P{k} {x!r} {y!r} {X!r} {Y!r} {Z!r}"
        for k, ((x, y), (X, Y, Z)) in enumerate(
            zip([[0.1, 0.2], [-0.3, 0.1], [0.2, -0.25]],
                [[1e300, 2e300, -5e300], [0.0, 1e300, -6e300], [2e300, 5e299, -5.5e300]],
                strict=True)
        )
    )  # fmt: skip
    path = write(tmp_path, rows)
    for extra in ([], ["--json"]):
        code, out, err = run(["solve", path, "--camera-constant", "1e-10", *extra])
        assert code == 2 and out == ""
        assert err.startswith(f"error: {path}: cannot solve: camera_constant: ")
        assert len(err.splitlines()) == 1


def test_fast_number_path_names_the_same_field_as_the_slow_one(tmp_path) -> None:
    # the parser converts a line's five numbers at once and builds a message only on failure:
    # the first bad field is still the one named, with its line
    from resection.cli import InputError, parse

    for bad, message in (("1e999", "y is not finite"), ("x", "y is not a number"),
                         ("nan", "y is not finite"), ("1..0", "y is not a number")):  # fmt: skip
        text = f"a 0 0 0 0 0\nb 1 0 1 0 0\nc 0 {bad} 0 1 0\nd 1 1 1 1 {bad}\n"
        with pytest.raises(InputError, match=rf"^f:3: {message}: "):
            parse(text, "f")
    ok = parse("a 1_0 -0 0 0 0\nb 1 0 1 0 0\nc 0 1 0 1 0 # note\n", "f")
    assert ok.image.tolist() == [[10.0, -0.0], [1.0, 0.0], [0.0, 1.0]]
