"""The symbolic Cayley rotation (eqs. 2–3): proofs, explicit form, inverse map, verdicts."""

from __future__ import annotations

import pytest
import sympy as sp
from sympy.algebras.quaternion import Quaternion

from derivations import cayley as C
from derivations import printed
from derivations.configurations import rational_configuration
from derivations.symbols import a, b, c, skew

ZERO3 = sp.zeros(3, 3)


def test_rotation_matrix_at_known_rotations() -> None:
    # tan(45°) = 1 about X: a quarter turn, counter-clockwise about X (known by hand).
    assert C.rotation(1, 0, 0) == sp.Matrix([[1, 0, 0], [0, 0, -1], [0, 1, 0]])
    assert C.rotation(0, 0, 1) == sp.Matrix([[0, -1, 0], [1, 0, 0], [0, 0, 1]])
    assert C.rotation(0, 0, 0) == sp.eye(3)


def test_rotation_matrix_matches_sympy_quaternion() -> None:
    # sympy's own quaternion → matrix formula is an independent reference for q = (1, a, b, c).
    reference = Quaternion(1, a, b, c).to_rotation_matrix()
    assert (C.rotation_matrix() - reference).applyfunc(sp.simplify) == ZERO3


def test_rotation_matrix_equals_definition_on_rationals() -> None:
    vals = (sp.Rational(1, 2), sp.Rational(-1, 3), sp.Rational(3, 4))
    s = skew(*vals)
    direct = (sp.eye(3) - s).LUsolve(sp.eye(3) + s)
    assert C.rotation(*vals) == direct


@pytest.mark.slow
def test_orthogonal_and_proper() -> None:
    assert C.orthogonality_residual() == ZERO3
    assert C.determinant_residual() == 0
    assert C.left_multiplier_residual() == ZERO3


def test_det_i_minus_s_is_positive_definite_form() -> None:
    assert sp.expand(C.det_i_minus_s() - (1 + a**2 + b**2 + c**2)) == 0


def test_explicit_form() -> None:
    d, n = C.explicit_form()
    assert sp.expand(d - (1 + a**2 + b**2 + c**2)) == 0
    assert all(e.is_polynomial(a, b, c) for e in n)
    assert (n / d - C.rotation_matrix()).applyfunc(sp.simplify) == ZERO3
    # At (1, 2, 3) the numerator is an integer matrix with denominator 15.
    assert n.subs({a: 1, b: 2, c: 3}) == sp.Matrix([[-11, -2, 10], [10, -5, 10], [2, 14, 5]])


def test_eq16_rotation_agrees_with_derived() -> None:
    comparison = C.compare_with_printed_eq16()
    assert comparison.printed == sp.Matrix(printed.equation("16").rotation)
    assert comparison.residuals == ZERO3
    assert comparison.agree and comparison.mismatches == []


def test_comparison_finds_a_planted_misprint() -> None:
    wrong = C.printed_eq16_rotation().copy()
    wrong[0, 1] = 2 * (a * b + c) / (1 + a**2 + b**2 + c**2)  # sign of c flipped
    comparison = C.compare_with_printed_eq16(wrong)
    assert not comparison.agree
    assert comparison.mismatches == [(1, 2)]
    assert sp.simplify(comparison.residuals[0, 1] + 4 * c / (1 + a**2 + b**2 + c**2)) == 0


def test_comparison_rejects_wrong_shape() -> None:
    with pytest.raises(ValueError, match="printed_rotation"):
        C.compare_with_printed_eq16(sp.eye(2))


@pytest.mark.slow
def test_inverse_map() -> None:
    diff, one_plus_trace = C.skew_part_relation()
    d = 1 + a**2 + b**2 + c**2
    assert (diff - 4 * skew() / d).applyfunc(sp.simplify) == ZERO3
    assert sp.simplify(one_plus_trace - 4 / d) == 0
    assert C.skew_part_residual() == ZERO3
    assert C.inverse_residual() == sp.zeros(3, 1)
    assert C.cayley_transform_residual() == ZERO3


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_inverse_map_on_rational_configurations(seed: int) -> None:
    cfg = rational_configuration(seed)
    assert tuple(C.inverse_map(cfg.rotation)) == cfg.cayley


@pytest.mark.slow
def test_quaternion_link() -> None:
    rq = C.quaternion_rotation()
    reference = Quaternion(C.q0, C.q1, C.q2, C.q3).to_rotation_matrix()
    assert (rq - reference).applyfunc(sp.simplify) == ZERO3
    first, second = C.quaternion_residuals()
    assert first == ZERO3
    assert second == sp.zeros(3, 1)


def test_rodrigues_is_the_rotation_about_n() -> None:
    assert C.rodrigues_is_exponential() == ZERO3
    # An independent instance: exp(θK) computed by sympy for n = (0, 0, 1), θ = π/3.
    k = skew(0, 0, 1)
    r = C.rodrigues(sp.sin(sp.pi / 3), sp.cos(sp.pi / 3)).subs({C.n1: 0, C.n2: 0, C.n3: 1})
    assert (r - (sp.pi / 3 * k).exp()).applyfunc(sp.simplify) == ZERO3


def test_tan_half_angle() -> None:
    claimed, half_angle, reconstruction = C.axis_angle_relation()
    assert half_angle == 0
    assert reconstruction == ZERO3
    assert claimed == sp.Matrix([C.n1, C.n2, C.n3]) * C.sin_t / (1 + C.cos_t)
    # 120° about (1, 1, 1)/√3 has (a, b, c) = tan 60° / √3 · (1, 1, 1) = (1, 1, 1).
    assert C.rotation(1, 1, 1) == sp.Matrix([[0, 0, 1], [1, 0, 0], [0, 1, 0]])


def test_half_turn() -> None:
    h = C.half_turn()
    d = 1 + a**2 + b**2 + c**2
    assert sp.expand(h.det_i_minus_s - d) == 0
    assert sp.simplify(h.det_i_plus_r_cayley - 8 / d) == 0
    assert sp.expand(h.det_i_plus_r_rodrigues - 4 * (1 + C.cos_t)) == 0
    assert h.det_i_plus_r_rodrigues.subs(C.cos_t, -1) == 0
    assert sp.simplify(h.one_plus_trace - 4 / d) == 0
    assert h.norm_limit == sp.oo


@pytest.mark.slow
def test_verdicts() -> None:
    vs = C.verdicts()
    assert [v.equation for v in vs] == ["2", "3"]
    assert all(v.verdict == "holds" for v in vs)
    assert vs[0].printed == printed.latex("2")
    assert vs[1].printed == printed.latex("3")
    assert all(v.corrected is None and v.proof for v in vs)
