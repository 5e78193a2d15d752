"""Helpers shared by several test modules (data loading, transcribed source formulas).

Import as ``from helpers import ...`` (pytest puts ``tests/`` on ``sys.path``). Notebooks do
not import from here; what they share with the tests lives in ``derivations``.
"""

from __future__ import annotations

import importlib.util
import json
import os
import shutil
import sys
from collections.abc import Callable
from pathlib import Path
from types import ModuleType
from typing import NoReturn

import numpy as np
import pytest

from resection import c_export, compiled, compiled_refine, rotations

DATA = Path(__file__).parent / "data"
ROOT = Path(__file__).resolve().parent.parent
#: The paper beside the repository (../shared/paper, or one folder further up).
PAPER_NAME = "000_f207845406cde245.txt"
PAPER_FOLDERS = (ROOT.parent / "shared" / "paper", ROOT.parent.parent / "shared" / "paper")


def paper() -> Path | None:
    """The paper's file where it is, else ``None``."""
    return next((f / PAPER_NAME for f in PAPER_FOLDERS if (f / PAPER_NAME).is_file()), None)


# --- tools the suite uses --------------------------------------------------------------------
#: Under CI=true a missing tool fails the tests that need it: CI installs every one (.ci/run),
#: so a skip there would hide a broken install. Elsewhere they skip, saying what to install.
IN_CI = os.environ.get("CI", "").lower() == "true"


def _lint_imports() -> str | None:
    beside = Path(sys.executable).with_name("lint-imports")
    return str(beside) if beside.exists() else shutil.which("lint-imports")


def _importable(name: str) -> Callable[[], bool]:
    return lambda: importlib.util.find_spec(name) is not None


#: name → (is it here?, what it is and how to install it)
TOOLS: dict[str, tuple[Callable[[], object], str]] = {
    "compiler": (c_export.compiler, "a C compiler (cc, or set CC): apt-get install gcc"),
    "compiled": (
        compiled.available,
        "the compiled P3P extension: reinstall with a C compiler present (pip install -e .)",
    ),
    "refine_helpers": (
        compiled_refine.available,
        "the compiled helper extension: reinstall with a C compiler present (pip install -e .)",
    ),
    "c++": (
        lambda: shutil.which(os.environ.get("CXX", "c++")),
        "a C++ compiler (c++, or set CXX): apt-get install g++",
    ),
    "poselib": (_importable("poselib"), "PoseLib: pip install poselib (pinned in environment.txt)"),
    "cv2": (
        _importable("cv2"),
        "OpenCV: pip install opencv-python-headless (pinned in environment.txt)",
    ),
    "lint-imports": (_lint_imports, "import-linter: pip install import-linter"),
    "singular": (lambda: shutil.which("Singular"), "Singular: apt-get install singular"),
    "chromium": (
        lambda: shutil.which("chromium") or shutil.which("chromium-browser"),
        "Debian's chromium: apt-get install chromium",
    ),
    "paper": (paper, f"the paper {PAPER_NAME} in ../shared/paper beside the repository"),
}


def examples(n: int) -> int:
    """Hypothesis examples for a test that wants ``n`` under the ``ci`` profile: scaled by the
    loaded profile's ``max_examples`` / 100 (conftest: ``ci`` 100, ``dev`` 25), at least 10."""
    from hypothesis import settings

    return max(10, round(n * settings().max_examples / 100))


def absent(what: str) -> NoReturn:
    """End the current test because ``what`` (a sentence saying what is missing and how to
    install it) is not here: a skip, or under CI=true a failure."""
    if IN_CI:
        pytest.fail(f"CI=true and {what} is missing", pytrace=False)
    pytest.skip(f"{what} is missing")


def require(*tools: str) -> None:
    """:func:`absent` for the first of ``tools`` (names of :data:`TOOLS`) that is not here.
    Tests take ``@pytest.mark.needs("name", …)`` (conftest calls this before the test) or
    call it where only one branch needs the tool."""
    for name in tools:
        present, what = TOOLS[name]
        if not present():
            absent(what)


def load_textbook(name: str) -> tuple[dict, np.ndarray, np.ndarray]:
    """(document, image points (n, 2), object points (n, 3)) of ``tests/data/<name>``."""
    d = json.loads((DATA / name).read_text(encoding="utf-8"))
    image = np.array([p["image"] for p in d["points"]], dtype=float)
    objects = np.array([p["object"] for p in d["points"]], dtype=float)
    return d, image, objects


def dewitt_m(omega: float, phi: float, kappa: float) -> np.ndarray:
    """Object → image matrix M of Wolf & Dewitt, element by element as printed in the book and
    as B. A. Dewitt's program ``resect`` builds it (its ``RotationMatrix()``, transcribed):
    an independent form of the ω-φ-κ convention (M = Rᵀ)."""
    so, co = np.sin(omega), np.cos(omega)
    sp, cp = np.sin(phi), np.cos(phi)
    sk, ck = np.sin(kappa), np.cos(kappa)
    return np.array(
        [
            [cp * ck, so * sp * ck + co * sk, -co * sp * ck + so * sk],
            [-cp * sk, -so * sp * sk + co * ck, co * sp * sk + so * ck],
            [sp, -so * cp, co * cp],
        ]
    )


#: Inputs (z = 1) on which a returned pose did not reproject (5.8e-8 and 1.2e-8 rad in an
#: earlier version of the solver): found by the survey behind tests/test_properties.py
#: (near-collinear object points, 1e-6 off the line; a 1e-3 rad half-angle field of view).
#: Every solution of a P3P problem reprojects exactly; a backward-stable solver reproduces
#: that whatever the conditioning.
BACKWARD_CASES = {
    "near_collinear": (
        [[-1.572632008228459, -2.653431677618897], [-4.260120181110161, 2.7592199527352816],
         [-2.739155986888634, -0.30406999715894667]],
        [[2.330283830242265, -3.3106493849961405, -3.4097174962436365],
         [6.310827979046921, 6.874242041436963, -2.701566509892882],
         [3.9224945871738774, 0.7633104303566632, -3.1264649696049833]],
    ),
    "narrow_fov": (
        [[-0.00028070815895425586, -0.00035173252745762814],
         [-0.0004539076823786136, -0.0009063814047925492],
         [0.0009423982941825053, -0.0008870702439104785]],
        [[-0.036693865786547514, 0.06988913541562274, -2.2875598855417385],
         [-0.019276926563358027, 0.03566990740364865, -1.1891720598121835],
         [-0.025447202475895478, 0.051575846904061036, -1.7178666358377253]],
    ),
}  # fmt: skip


def reprojection_angles(
    rotation: np.ndarray, centre: np.ndarray, image: np.ndarray, objects: np.ndarray, z: float = 1.0
) -> np.ndarray:
    """Angle (rad, per point) between each image ray (x, y, −z) and the ray of its object point
    under the pose of eq. 1 (arctan2 of cross and dot: resolves angles down to rounding)."""
    v = np.column_stack([image, -z * np.ones(len(image))])
    u = (objects - centre) @ rotation  # = λ v for an exact pose
    return np.arctan2(np.linalg.norm(np.cross(u, v), axis=1), np.sum(u * v, axis=1))


def clear_caches(*modules: ModuleType) -> None:
    """Clear every functools cache of the given modules (derivations recomputed from scratch)."""
    for module in modules:
        for obj in vars(module).values():
            if callable(getattr(obj, "cache_clear", None)):
                obj.cache_clear()


# --------------------------------------------------------------- 180° rotations

BASE_IMAGE = np.array([[0.21, -0.13], [-0.34, 0.07], [0.05, 0.38]])
BASE_DEPTH = np.array([4.0, 5.5, 4.7])


def rotated_problem(r: np.ndarray, centre=(10.0, -20.0, 30.0)):
    """(image, objects, centre) of one fixed geometry (z = 1) seen with rotation r."""
    centre = np.asarray(centre)
    u = BASE_DEPTH[:, None] * np.column_stack([BASE_IMAGE, -np.ones(3)])
    return BASE_IMAGE, centre + u @ r.T, centre


HALF_TURNS = {
    "x": np.diag([1.0, -1.0, -1.0]),
    "y": np.diag([-1.0, 1.0, -1.0]),
    "z": np.diag([-1.0, -1.0, 1.0]),
    "xy": rotations.axis_angle_to_matrix([1.0, 1.0, 0.0], np.pi),
    "xyz": rotations.axis_angle_to_matrix([1.0, -2.0, 3.0], np.pi),
}
