"""Textbook data against printed results, and the sources' angle conventions.

No citable *published* exterior orientation was found for any of the three textbook data sets
(``tests/data/textbook_*.json`` say so, with what was found instead). What is checked here:

* Wolf & Dewitt: the output of the book author's own program ``resect`` (B. A. Dewitt, public
  domain) on its own sample data, as printed by that program (4 decimals, stored in
  ``author_program_result``) — centre, ω-φ-κ, standard deviations, residuals and s0, the last
  three after converting the program's s0 convention (divisor 2n) to ours (2n − 6).
* The rotation conventions the JSON files state for their sources, element by element against
  the formulas transcribed from the sources (Dewitt's ``RotationMatrix()``; the a1…c3 of the
  Chinese course material for Zhang, Pan & Wang), so that a published result, once found, is
  compared in the right angle system.

Agreement is required to half a unit of the last printed digit.
"""

from __future__ import annotations

import numpy as np
import pytest
from helpers import load_textbook

from resection import resect, rotations

# float rounding of the comparison itself, on top of half a unit of the last printed digit
SLACK = 1e-12


def _half_unit(decimals: int) -> float:
    return 0.5 * 10.0**-decimals + SLACK


# ------------------------------------------------------------------ source conventions


def zhang_r(phi: float, omega: float, kappa: float) -> np.ndarray:
    """Image → object R = [[a1, a2, a3], [b1, b2, b3], [c1, c2, c3]] of the Chinese φ-ω-κ system
    (Zhang, Pan & Wang), elements as transcribed from the sources cited in the JSON."""
    sf, cf = np.sin(phi), np.cos(phi)
    so, co = np.sin(omega), np.cos(omega)
    sk, ck = np.sin(kappa), np.cos(kappa)
    return np.array(
        [
            [cf * ck - sf * so * sk, -cf * sk - sf * so * ck, -sf * co],
            [co * sk, co * ck, -so],
            [sf * ck + cf * so * sk, -sf * sk + cf * so * ck, cf * co],
        ]
    )


# (Dewitt's M = Rᵀ with R = opk_to_matrix, the JSON's statement: tests/test_rotations.py)


@pytest.mark.parametrize("seed", range(5))
def test_zhang_matrix_is_ry_of_minus_phi_rx_rz(seed: int) -> None:
    phi, omega, kappa = np.random.default_rng(seed).uniform(-1.5, 1.5, 3)
    composed = (
        rotations.opk_to_matrix([0.0, -phi, 0.0])
        @ rotations.opk_to_matrix([omega, 0.0, 0.0])
        @ rotations.opk_to_matrix([0.0, 0.0, kappa])
    )
    assert np.abs(zhang_r(phi, omega, kappa) - composed).max() < 1e-15
    # and it is not the right-handed R_Y(φ) R_X(ω) R_Z(κ) the data file used to state
    right_handed = (
        rotations.opk_to_matrix([0.0, phi, 0.0])
        @ rotations.opk_to_matrix([omega, 0.0, 0.0])
        @ rotations.opk_to_matrix([0.0, 0.0, kappa])
    )
    assert np.abs(zhang_r(phi, omega, kappa) - right_handed).max() > 1e-3


# ------------------------------------------------------- Wolf & Dewitt: author's program


def test_wolf_dewitt_sample_reproduces_the_author_program_output() -> None:
    d, image, objects = load_textbook("textbook_wolf_dewitt_resect_sample.json")
    ref = d["author_program_result"]
    tol = _half_unit(ref["precision"])
    res = resect(image, objects, d["camera_constant"], principal_point=d["principal_point"])
    assert res.converged
    # the program's angles are ω, φ, κ of M = Rᵀ (checked above), printed in degrees
    assert np.abs(np.degrees(res.opk) - ref["omega_phi_kappa_deg"]).max() <= tol
    assert np.abs(res.centre - ref["centre"]).max() <= tol

    # its residuals are computed minus measured; ours (image − reprojection) the opposite sign
    for point, ours in zip(d["points"], res.residuals, strict=True):
        assert np.abs(-ours - ref["residuals_mm"][point["id"]]).max() <= tol

    # its s0 divides by 2n, ours by the redundancy 2n − 6; its ± scale with its s0
    n = len(d["points"])
    to_program = np.sqrt((2 * n - 6) / (2 * n))
    assert abs(res.sigma0 * to_program - ref["standard_error_of_unit_weight_mm"]) <= tol
    sd = res.standard_deviations * to_program
    printed = ref["standard_deviations"]
    assert np.abs(sd[:3] - printed["centre"]).max() <= tol
    assert np.abs(np.degrees(sd[3:]) - printed["omega_phi_kappa_deg"]).max() <= tol
    assert ref["degrees_of_freedom"] == 2 * n - 6
