"""Eqs. 1 and 4–12: every verdict backed by a symbolic proof, every erratum by a counterexample.

The expected verdicts below were established by the proofs in this file (exact sympy
identities), not copied from the code under test. The last group of tests perturbs the
model (eq. 1) and checks that the derived eq. 12 follows, so the derived forms cannot be
typed-in copies of the printed ones.
"""

from __future__ import annotations

import pytest
import sympy as sp
from helpers import clear_caches

from derivations import collinearity, printed
from derivations import scale_factors as sf
from derivations.configurations import rational_configuration
from derivations.symbols import (
    DIFFERENCES,
    PAIRS,
    X0,
    Y0,
    Z0,
    Xd,
    Yd,
    Zd,
    a,
    b,
    c,
    lam,
    x,
    y,
    z,
)

EXPECTED = {
    "1": "holds",
    "4": "holds",
    "5": "holds",
    "6": "holds",
    "7": "holds",
    "8": "holds",
    "9": "erratum",
    "10": "erratum",
    "11": "erratum",
    "12": "holds",
}


def zero(e: sp.Expr) -> bool:
    return sp.expand(sp.cancel(e)) == 0


def all_verdicts() -> dict[str, object]:
    return {v.equation: v for v in collinearity.verdicts() + sf.verdicts()}


@pytest.mark.slow
def test_expected_verdicts() -> None:
    got = {k: v.verdict for k, v in all_verdicts().items()}
    assert got == EXPECTED


def test_errata_have_corrected_form_why_and_counterexample() -> None:
    for number, v in all_verdicts().items():
        assert v.printed == printed.latex(number)
        assert v.proof, number
        if v.verdict == "erratum":
            assert v.corrected and v.corrected != v.printed
            assert v.why and v.counterexample
        else:
            assert v.corrected is None and v.counterexample is None


# --- eq. 1 ---------------------------------------------------------------------------------


@pytest.mark.parametrize("i", [1, 2, 3])
def test_eq1_printed_is_the_model(i: int) -> None:
    assert all(zero(e) for e in collinearity.printed_eq1_residual(i) - collinearity.collinearity(i))


def test_eq1_rotation_orthogonal_and_luhmann_form() -> None:
    assert collinearity.orthogonality_residual() == sp.zeros(3, 3)
    assert all(r == 0 for r in collinearity.luhmann_residuals())
    # the Luhmann form has the camera constant and the third row of Rᵀ in the denominator
    lx, _ = collinearity.luhmann_form(1)
    assert z in lx.free_symbols and X0 in lx.free_symbols


# --- eqs. 4–7 ------------------------------------------------------------------------------


def test_eq4_left_multiplier_and_printed_form() -> None:
    assert collinearity.left_multiplier_identity() == sp.zeros(3, 3)
    eq = printed.equation("4").equation()
    p = printed.P_INDEX
    for i in (1, 2, 3):
        sub = {p["X"]: sp.Symbol(f"X_{i}", real=True), p["Y"]: sp.Symbol(f"Y_{i}", real=True)}
        sub |= {p["Z"]: sp.Symbol(f"Z_{i}", real=True), p["x"]: x[i], p["y"]: y[i]}
        sub |= {p["lam"]: lam[i]}
        res = (eq.lhs - eq.rhs).subs(sub) + collinearity.multiplied(i)
        assert all(zero(e) for e in res)


def test_eq5_printed_equals_derived() -> None:
    for e, f in zip(printed.equation("5"), collinearity.nine_equations(), strict=True):
        assert e.rhs == 0 and zero(e.lhs - f)


def test_eq6_printed_equals_derived_and_centre_is_gone() -> None:
    derived = [f for p in PAIRS for f in collinearity.difference_equations()[p]]
    for e, f in zip(printed.equation("6"), derived, strict=True):
        assert e.rhs == 0 and zero(e.lhs - f)
        assert not {X0, Y0, Z0} & f.free_symbols


def test_eq7_definition_matches_symbols() -> None:
    assert {e.lhs: e.rhs for e in printed.equation("7")} == DIFFERENCES
    assert PAIRS == ((1, 2), (2, 3), (3, 1))


# --- eq. 8 ---------------------------------------------------------------------------------


@pytest.mark.parametrize("pair", PAIRS)
def test_eq8_printed_equals_solved(pair: tuple[int, int]) -> None:
    i, j = pair
    assert zero(sf.denominator(pair) - (Zd[pair] - (lam[i] - lam[j]) * z))
    for key in ("a", "b"):
        assert zero(printed.equation("8")[PAIRS.index(pair)][key].rhs - sf.eq8(pair)[key])
    # and the solved values really solve rows 1 and 2 of eq. 6
    fx, fy, _ = collinearity.difference_equations()[pair]
    assert zero(fx.subs(b, sf.eq8(pair)["b"])) and zero(fy.subs(a, sf.eq8(pair)["a"]))


def test_eq8_denominator_on_model_and_degenerate_case() -> None:
    """D_ij = e₃·(I + R)(λ_i v_i − λ_j v_j); zero for a vertical photo with λ_i = λ_j."""
    assert all(sf.denominator_on_model(p) == 0 for p in PAIRS)
    cfg = sf.degenerate_configuration()
    assert cfg.cayley == (0, 0, 0) and cfg.scales[0] == cfg.scales[1]
    sub = cfg.substitution()
    assert sf.denominator((1, 2)).subs(sub) == 0
    assert sf.denominator((2, 3)).subs(sub) != 0
    # rows 1 and 2 of eq. 6 hold on it but no longer involve b, a: eq. 8 is 0/0 there
    fx, fy, _ = collinearity.difference_equations()[(1, 2)]
    partial = {k: v for k, v in sub.items() if k not in (a, b, c)}
    assert sp.expand(fx.subs(partial)).coeff(b) == 0 and sp.expand(fy.subs(partial)).coeff(a) == 0
    assert sf.degenerate_case() == {
        "D_12": 0,
        "b_numerator": 0,
        "a_numerator": 0,
        "eq12": (0, 0, 0),
    }


# --- eqs. 9–11: errata ---------------------------------------------------------------------


@pytest.mark.parametrize("pair", PAIRS)
def test_eq9_misprint_proof(pair: tuple[int, int]) -> None:
    i, _ = pair
    xij = printed.x_pair[pair]
    assert zero(sf._residual(sf.corrected_eq9(pair)) - collinearity.difference_equations()[pair][2])
    assert zero(sf.misprint_factor("9", pair) - b * lam[i] * (x[i] - xij))
    assert sf.rescuing_readings("9", pair) == (x[i],)


@pytest.mark.parametrize("pair", PAIRS)
def test_eq10_misprint_proof(pair: tuple[int, int]) -> None:
    i, _ = pair
    xij = printed.x_pair[pair]
    assert zero(sf._residual(sf.corrected_eq10(pair)) - sf.eq10(pair))
    # printed − derived = λ_i (x_ij − x_i) · N_b, where b = −N_b / D_ij (eq. 8)
    n_b = -sf.eq8(pair)["b"] * sf.denominator(pair)
    assert zero(sf.misprint_factor("10", pair) - lam[i] * (xij - x[i]) * n_b)
    assert sf.rescuing_readings("10", pair) == (x[i],)


@pytest.mark.parametrize("pair", PAIRS)
def test_eq11_misprint_proof(pair: tuple[int, int]) -> None:
    i, j = pair
    assert c not in sf.eq11(pair).free_symbols  # "c cancels"
    assert zero(sf._residual(sf.corrected_eq11(pair)) - sf.eq11(pair))
    assert zero(
        sf.misprint_factor("11", pair) - z**2 * ((y[i] - lam[j]) ** 2 - (lam[i] - lam[j]) ** 2)
    )


@pytest.mark.parametrize("number", ["9", "10", "11"])
def test_counterexample_printed_fails_corrected_holds(number: str) -> None:
    """Recompute the stored counterexample independently from its seed."""
    ce = sf.counterexample(number)
    cfg = rational_configuration(ce["seed"])
    sub = cfg.substitution()
    # it is an instance of the model: the derived eq. 6 vanishes on it
    for rows in collinearity.difference_equations().values():
        assert all(sp.cancel(f.subs(sub)) == 0 for f in rows)
    corrected = {"9": sf.corrected_eq9, "10": sf.corrected_eq10, "11": sf.corrected_eq11}[number]
    for k, (i, j) in enumerate(PAIRS):
        reading = {printed.x_pair[(i, j)]: sub[x[i]] - sub[x[j]]}  # x_ij := x_i − x_j
        e = printed.equation(number)[k]
        printed_value = sp.cancel((e.lhs - e.rhs).subs(reading).subs(sub))
        corrected_value = sp.cancel(sf._residual(corrected((i, j))).subs(sub))
        assert printed_value != 0 and corrected_value == 0
        assert ce["printed_residual"][str((i, j))] == str(printed_value)


# --- eq. 12 and its geometry ---------------------------------------------------------------


def test_eq12_printed_equals_derived_and_holds_on_model() -> None:
    for k, d in enumerate(sf.scale_factor_system()):
        e = printed.equation("12")[k]
        assert zero(e.lhs - e.rhs - d)
    assert all(r == 0 for r in sf.model_geometry_identities())
    checks = sf.eq12_consistency()
    assert checks == {k: True for k in checks}


def test_eq12_is_grunerts_law_of_cosines() -> None:
    form = sf.cosine_form()
    for g, e in zip(form.system, sf.scale_factor_system(), strict=True):
        assert zero(g.subs(form.substitution) - e)
    # exact instance: s_i = |P_i − O| = λ_i |v_i| and d_ij = |P_i − P_j|
    cfg = rational_configuration(3)
    centre = sp.Matrix(cfg.centre)
    for i, (pt, li, (xi, yi)) in enumerate(zip(cfg.objects, cfg.scales, cfg.image, strict=True)):
        ray = sp.Matrix(pt) - centre
        v2 = xi**2 + yi**2 + cfg.camera_constant**2
        assert ray.dot(ray) == li**2 * v2, i
    sub = cfg.substitution()
    assert all(e.subs(sub) == 0 for e in sf.scale_factor_system())


# --- the derived forms come from the model ---------------------------------------------------


@pytest.fixture
def fresh(monkeypatch: pytest.MonkeyPatch):
    clear_caches(collinearity, sf)
    yield monkeypatch
    monkeypatch.undo()
    clear_caches(collinearity, sf)


@pytest.mark.slow
def test_derived_eq12_follows_a_scaled_rotation(fresh: pytest.MonkeyPatch) -> None:
    """Model X = X0 + λ·(k R)·v: the derivation must give eq. 12 with λ → kλ."""
    k = sp.Symbol("k", positive=True)
    original = collinearity.rotation_matrix
    fresh.setattr(collinearity, "rotation_matrix", lambda: k * original())
    for n, d in enumerate(sf.scale_factor_system()):
        e = printed.equation("12")[n]
        expected = (e.lhs - e.rhs).subs({lam[i]: k * lam[i] for i in (1, 2, 3)}, simultaneous=True)
        assert zero(d - expected)
    assert {v.equation: v.verdict for v in sf.verdicts()}["12"] != "holds"


@pytest.mark.slow
def test_derived_eq12_follows_a_shifted_principal_point(fresh: pytest.MonkeyPatch) -> None:
    """Image vector (x − ξ, y − η, −z) (reduced coordinates): eq. 12 with x → x − ξ, y → y − η."""
    xi, eta = sp.symbols("xi eta", real=True)
    fresh.setattr(collinearity, "image_vector", lambda i: sp.Matrix([x[i] - xi, y[i] - eta, -z]))
    for n, d in enumerate(sf.scale_factor_system()):
        e = printed.equation("12")[n]
        shift = {x[i]: x[i] - xi for i in (1, 2, 3)} | {y[i]: y[i] - eta for i in (1, 2, 3)}
        assert zero(d - (e.lhs - e.rhs).subs(shift, simultaneous=True))
    assert Xd[(1, 2)] in sf.scale_factor_system()[0].free_symbols
    assert Yd[(1, 2)] in sf.scale_factor_system()[0].free_symbols


@pytest.mark.slow
def test_collinearity_verdicts_are_recomputed_from_the_model(fresh: pytest.MonkeyPatch) -> None:
    """With a non-rotation (k R, k ≠ 1) in the model, eqs. 1, 4, 5 can no longer be proven."""
    k = sp.Symbol("k", positive=True)
    original = collinearity.rotation_matrix
    fresh.setattr(collinearity, "rotation_matrix", lambda: k * original())
    got = {v.equation: v.verdict for v in collinearity.verdicts()}
    assert got["1"] != "holds" and got["4"] != "holds" and got["5"] != "holds"


@pytest.mark.slow
def test_verdicts_rest_on_every_stated_fact(fresh: pytest.MonkeyPatch) -> None:
    """Each fact a proof text of eqs. 8–12 states is checked: one failing makes the verdict
    "unchecked" (never "holds" or "erratum" on a proof that did not go through)."""
    real = sf.eq12_consistency()
    for key in real:
        fresh.setattr(sf, "eq12_consistency", lambda key=key: {**real, key: False})
        assert sf._eq12_verdict().verdict == "unchecked", key
    degenerate = sf.degenerate_case()
    for key in ("a_numerator", "b_numerator"):  # eq. 8 is 0/0 there, says the text
        fresh.setattr(sf, "degenerate_case", lambda key=key: {**degenerate, key: sp.Integer(7)})
        assert sf._eq8_verdict().verdict == "unchecked", key
    # eq. 11: printed − derived is the factor the text states, not any other
    verdict = sf._erratum_or_unchecked(
        "11",
        [sf.corrected_eq11(p) for p in PAIRS],
        [sf.eq11(p) for p in PAIRS],
        "why",
        "proof",
        stated_factor=lambda p: z**2 * (y[p[0]] - lam[p[0]]),
    )
    assert verdict.verdict == "unchecked"
