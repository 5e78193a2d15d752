"""Helpers shared by several test modules (data loading, transcribed source formulas).

Import as ``from helpers import ...`` (pytest puts ``tests/`` on ``sys.path``). Notebooks do
not import from here; what they share with the tests lives in ``derivations``.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

DATA = Path(__file__).parent / "data"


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
