"""Model readers (COLMAP, Bundler, ω-φ-κ) and the ``model`` command, on files written from a
seeded synthetic scene with known poses (tests/model_files.py)."""

from __future__ import annotations

import io
import json
from pathlib import Path

import numpy as np
import pytest
from model_files import opk_angles, scene, write_bundler, write_colmap, write_opk

import resection
from resection.cli import main
from resection.formats import FormatError, detect, read_model
from resection.formats import colmap as colmap_reader

SCENE = scene()


@pytest.fixture
def models(tmp_path: Path) -> dict[str, Path]:
    write_colmap(tmp_path / "colmap", SCENE)
    (tmp_path / "bundler").mkdir()
    write_bundler(tmp_path / "bundler" / "bundle.out", SCENE)
    write_opk(tmp_path / "opk", SCENE)
    return {
        "colmap": tmp_path / "colmap",
        "bundler": tmp_path / "bundler" / "bundle.out",
        "opk": tmp_path / "opk",
    }


@pytest.mark.parametrize("fmt", ["colmap", "bundler", "opk"])
def test_reader_poses_and_correspondences_reproduce_the_scene(models, fmt: str) -> None:
    images = read_model(models[fmt])
    assert detect(models[fmt]) == fmt
    assert len(images) == len(SCENE.rvecs)  # (Bundler's unreconstructed camera is skipped)
    for i, img in enumerate(images):
        r, x0 = SCENE.truth(i)
        assert np.abs(img.pose.rotation - r).max() < 1e-12
        assert np.abs(img.pose.centre - x0).max() < 1e-10
        assert img.image_points.shape[0] == img.object_points.shape[0] >= 50
        # the correspondences are eq. 1's: the n-point solution from them is the true pose
        res = resection.resect(img.image_points, img.object_points, img.camera_constant)
        assert np.abs(res.rotation - r).max() < 1e-10
        assert np.abs(res.centre - x0).max() < 1e-8
    if fmt == "bundler":
        assert [img.name for img in images] == [f"view_{i}.jpg" for i in range(len(images))]


def test_colmap_distortion_and_axes_are_applied(models) -> None:
    img = read_model(models["colmap"])[0]
    assert img.camera.y_axis == "down" and img.camera.k1 == -0.12
    # the measurements are distorted pixels; the image points are not the naive conversion
    naive = np.stack(
        [img.measurements[:, 0] - img.camera.cx, img.camera.cy - img.measurements[:, 1]], 1
    )
    assert np.abs(img.image_points - naive).max() > 1.0


def test_opk_angles_in_gon(models) -> None:
    text = (models["opk"] / "orientations.txt").read_text()
    assert "# angles: gon" in text
    img = read_model(models["opk"])[1]
    gon = opk_angles(img.pose.rotation) * 200 / np.pi
    first = [float(v) for v in text.splitlines()[5].split()[4:]]
    assert np.abs(gon - first).max() < 1e-10


def test_colmap_printed_quaternions_are_normalised_within_the_tolerance(tmp_path: Path) -> None:
    write_colmap(tmp_path, SCENE, quaternion_digits=7)  # |q| − 1 up to ~1e-7, as COLMAP prints
    images = read_model(tmp_path)
    for i, img in enumerate(images):
        assert np.abs(img.pose.rotation - SCENE.truth(i)[0]).max() < 1e-6
    with pytest.raises(FormatError, match=r"images\.txt:2: QW QX QY QZ: quaternion must be"):
        colmap_reader.read(tmp_path, quaternion_tolerance=1e-12)


def test_from_poselib_tolerance() -> None:
    q = np.array([0.5, 0.5, 0.5, 0.5]) * (1 + 9e-8)
    pose = resection.Pose.from_poselib(q, [0.0, 0.0, 1.0])  # default: text tolerance 1e-6
    assert np.abs(pose.rotation.T @ pose.rotation - np.eye(3)).max() < 1e-15
    with pytest.raises(ValueError, match="unit quaternion"):
        resection.Pose.from_poselib(q, [0.0, 0.0, 1.0], tol=1e-9)


def _edit(path: Path, lineno: int, new: str) -> None:
    lines = path.read_text().splitlines()
    lines[lineno - 1] = new
    path.write_text("\n".join(lines) + "\n")


@pytest.mark.parametrize(
    ("fmt", "file", "lineno", "new", "message"),
    [
        ("colmap", "cameras.txt", 2, "1 OPENCV 1600 1200 1400 1390 803", "expected 12 fields"),
        ("colmap", "cameras.txt", 2, "1 FISHEYE 1600 1200 1 2 3 4", "camera model 'FISHEYE'"),
        ("colmap", "images.txt", 2, "1 1 0 0 0 0 0 0 7 a.jpg", "CAMERA_ID 7 is not in"),
        ("colmap", "images.txt", 2, "1 2 0 0 0 0 0 0 1 a.jpg", "quaternion must be"),
        ("colmap", "images.txt", 3, "10.0 20.0 99999", "POINT3D_ID 99999 is not in"),
        ("colmap", "images.txt", 3, "10.0 20.0", "X Y POINT3D_ID triples"),
        ("colmap", "points3D.txt", 3, "2 1.0 x 3.0 0 0 0 0", "Y is not a number"),
        ("bundler", "bundle.out", 30, "1 9 0 1.0 2.0", "camera index 9 outside"),
        ("bundler", "bundle.out", 2, "5", "expected 2 fields"),
        ("bundler", "bundle.out", 4, "1 0", "a row of R"),
        ("bundler", "bundle.out", 4, "1 0.1 0", "R is not a rotation"),
        ("opk", "orientations.txt", 1, "# camera_constant: -5", "focal lengths must be positive"),
        ("opk", "orientations.txt", 3, "# angles: grad", "angles must be one of"),
        ("opk", "orientations.txt", 5, "img0 1 2 3 4 5", "expected 7 fields"),
        ("opk", "image_points.txt", 1, "img9 p0 1 2", "image 'img9' is not in"),
        ("opk", "object_points.txt", 2, "p0 1 2 3", "point 'p0' given twice"),
    ],
)
def test_malformed_files_name_file_and_line(models, fmt, file, lineno, new, message) -> None:
    path = models[fmt] if models[fmt].is_dir() else models[fmt].parent
    _edit(path / file, lineno, new)
    with pytest.raises(FormatError) as info:
        read_model(models[fmt])
    text = str(info.value)
    where = f"{path / file}:{lineno}:"
    assert text.startswith(where), text
    assert message in text
    # and the command line: exit 2, the message, nothing on standard output
    out, err = io.StringIO(), io.StringIO()
    assert main(["model", str(models[fmt])], stdout=out, stderr=err) == 2
    assert out.getvalue() == ""
    assert err.getvalue().startswith(f"error: {where}") and "Traceback" not in err.getvalue()


def test_missing_file_and_unknown_format(tmp_path: Path) -> None:
    out, err = io.StringIO(), io.StringIO()
    assert main(["model", str(tmp_path)], stdout=out, stderr=err) == 2
    assert "cannot tell the format" in err.getvalue() and out.getvalue() == ""
    err = io.StringIO()
    assert main(["model", str(tmp_path), "--format", "colmap"], stdout=out, stderr=err) == 2
    assert err.getvalue().startswith(f"error: {tmp_path / 'cameras.txt'}: cannot read")


@pytest.mark.parametrize("fmt", ["colmap", "bundler", "opk"])
def test_model_command_reports_per_image_differences(models, fmt: str) -> None:
    out, err = io.StringIO(), io.StringIO()
    status = main(["model", str(models[fmt]), "--json"], stdout=out, stderr=err)
    assert status == 0, err.getvalue()
    doc = json.loads(out.getvalue())
    assert len(doc["images"]) == len(SCENE.rvecs)
    for row in doc["images"]:
        assert row["status"] == "converged"
        assert row["inliers"] == row["points"]
        assert row["centre_difference"] < 1e-8
        assert row["rotation_difference_degrees"] < 1e-7
    table = io.StringIO()
    assert main(["model", str(models[fmt])], stdout=table, stderr=io.StringIO()) == 0
    assert "ΔX0" in table.getvalue() and table.getvalue().count("converged") == len(SCENE.rvecs)


def test_model_command_rejects_a_bad_threshold(models) -> None:
    err = io.StringIO()
    assert main(["model", str(models["colmap"]), "--threshold", "-1"], stderr=err) == 2
    assert err.getvalue().startswith("error: --threshold")


@pytest.mark.parametrize("fmt", ["colmap", "bundler", "opk"])
def test_byte_order_marks_and_line_ends_do_not_change_the_model(models, fmt: str) -> None:
    # a BOM (it hid the ω-φ-κ directive on the first line), CRLF and CR line ends, and a
    # comment holding U+2028 (str.splitlines split there, so the rest read as data)
    want = read_model(models[fmt], fmt)
    files = [p for p in Path(models[fmt]).parent.rglob("*.txt")] if fmt == "bundler" else []
    files += [models[fmt]] if fmt == "bundler" else sorted(Path(models[fmt]).glob("*.txt"))
    for path in files:
        text = path.read_text(encoding="utf-8")
        text = "# a comment\u2028 1 2 3 4 5 6\n" + text if fmt != "bundler" else text
        ends = "\r\n" if path.name.startswith(("o", "p", "b")) else "\r"
        path.write_bytes(b"\xef\xbb\xbf" + text.replace("\n", ends).encode("utf-8"))
    got = read_model(models[fmt], fmt)
    assert [g.name for g in got] == [w.name for w in want]
    for g, w in zip(got, want, strict=True):
        assert np.array_equal(g.image_points, w.image_points)
        assert np.array_equal(g.object_points, w.object_points)
        assert g.camera_constant == w.camera_constant


@pytest.mark.parametrize("fmt", ["colmap", "bundler", "opk"])
def test_a_file_past_the_size_limit_is_refused(models, fmt: str, monkeypatch) -> None:
    from resection.formats import _text

    monkeypatch.setattr(_text, "MAX_FILE_BYTES", 100)
    with pytest.raises(FormatError, match=r"larger than the limit of 100 bytes"):
        read_model(models[fmt], fmt)


@pytest.mark.skipif(not Path("/dev/zero").exists(), reason="no /dev/zero here")
def test_an_endless_file_is_refused_promptly() -> None:
    with pytest.raises(FormatError, match=r"^/dev/zero: larger than the limit"):
        read_model("/dev/zero", "bundler")


def test_model_output_is_strict_json_and_escapes_names(tmp_path: Path) -> None:
    # an image name with an escape sequence and a bidi override, and a file centre 1e200 away
    # (its difference from the resected centre squared to inf in the norm: JSON "Infinity")
    write_opk(tmp_path, SCENE)
    name = "img\x1b[31m0\u202e"
    for file in ("orientations.txt", "image_points.txt"):
        path = tmp_path / file
        lines = path.read_text().splitlines()
        lines = [name + line[4:] if line.startswith("img0 ") else line for line in lines]
        if file == "orientations.txt":
            lines = [
                " ".join([f[0], "1e200", *f[2:]]) if f[0] == name else " ".join(f)
                for f in (line.split(" ") for line in lines)
            ]
        path.write_text("\n".join(lines) + "\n")
    out, err = io.StringIO(), io.StringIO()
    code = main(["model", "--json", str(tmp_path)], stdout=out, stderr=err)
    assert code == 0, err.getvalue()
    data = json.loads(out.getvalue(), parse_constant=lambda c: pytest.fail(f"non-JSON {c}"))
    first = next(r for r in data["images"] if r["image"].startswith("img\\x1b"))
    assert first["image"] == "img\\x1b[31m0\\u202e"
    assert first["centre_difference"] == pytest.approx(1e200, rel=1e-12)
    assert err.getvalue() == ""  # no numpy warning, no raw escape
    table = io.StringIO()
    assert main(["model", str(tmp_path)], stdout=table, stderr=io.StringIO()) == 0
    assert "\x1b" not in table.getvalue() and "\u202e" not in table.getvalue()


@pytest.mark.parametrize("fmt", ["colmap", "bundler", "opk"])
def test_a_model_without_images_is_an_error(tmp_path: Path, fmt: str) -> None:
    empty = tmp_path / fmt
    if fmt == "colmap":
        empty.mkdir()
        for name in ("cameras.txt", "images.txt", "points3D.txt"):
            (empty / name).write_text("# nothing\n")
    elif fmt == "bundler":
        empty.write_text("# Bundle file v0.3\n0 0\n")
    else:
        empty.mkdir()
        (empty / "orientations.txt").write_text("# camera_constant: 100\n")
        (empty / "image_points.txt").write_text("")
        (empty / "object_points.txt").write_text("")
    for argv in (["model", "--format", fmt, str(empty)], ["model", "--json", "--format", fmt,
                                                           str(empty)]):  # fmt: skip
        out, err = io.StringIO(), io.StringIO()
        assert main(argv, stdout=out, stderr=err) == 2
        assert err.getvalue() == f"error: {empty}: the model has no oriented images\n"
        assert out.getvalue() == ""


def test_opk_directives_take_a_trailing_comment_as_solve_does(tmp_path: Path) -> None:
    write_opk(tmp_path / "plain", SCENE)
    write_opk(tmp_path / "commented", SCENE)
    path = tmp_path / "commented" / "orientations.txt"
    lines = path.read_text().splitlines()
    lines = [f"{line}   # {k} comment" if line.startswith("# ") and ":" in line else line
             for k, line in enumerate(lines)]  # fmt: skip
    path.write_text("\n".join(lines) + "\n")
    plain, commented = read_model(tmp_path / "plain"), read_model(tmp_path / "commented")
    assert [p.camera_constant for p in plain] == [c.camera_constant for c in commented]
    for p, c in zip(plain, commented, strict=True):
        assert np.array_equal(p.image_points, c.image_points)
