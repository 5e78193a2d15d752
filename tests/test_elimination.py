"""Eliminating λ2, λ3 from eq. 12 four ways, the solutions, the CLI."""

from __future__ import annotations

import json
import subprocess
import sys
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest
import sympy as sp

from derivations.configurations import rational_configuration
from derivations.elimination import eliminant as el
from derivations.elimination import groebner, resultants, solutions, systems
from derivations.elimination.common import ratio_if_proportional

L1, L2, L3 = systems.LAMBDAS
S1, S2, S3 = (systems.S[i] for i in (1, 2, 3))
DATA = Path(__file__).parent / "data"
EXAMPLE = DATA / "eliminate_example.json"


def _values(seed: int):
    c = rational_configuration(seed)
    return c, systems.instance_values(c.image, c.objects, c.camera_constant)


# --- the forms of eq. 12 and their link ------------------------------------------------------


@pytest.mark.slow
def test_gram_form_is_derived_eq12():
    assert systems.gram_matches_eq12()


def test_cosine_form_maps_to_gram_form():
    assert systems.cosine_matches_gram()


@pytest.mark.slow
def test_cosine_and_gram_eliminants_are_one_polynomial():
    k = el.cosine_gram_link()
    assert not k.has(L1) and k != 0


# --- four routes, symbolic ---------------------------------------------------------------------


@pytest.fixture(scope="module")
def cosine_routes():
    system, lams = el.form_system("cosine")
    return el.route_eliminants(system, lams)


@pytest.mark.slow
def test_four_routes_identical_symbolic_cosine(cosine_routes):
    ks = el.proportionality(cosine_routes, S1)
    assert set(ks) == set(el.METHODS)
    ref = cosine_routes["sylvester"].eliminant
    for name, route in cosine_routes.items():
        assert sp.expand(route.eliminant.as_expr() - ks[name] * ref.as_expr()) == 0, name
    # Dixon's extraneous factor is −2 cos γ23
    assert sp.simplify(cosine_routes["dixon"].extraneous / systems.COS[(2, 3)]) == -2


@pytest.mark.slow
def test_three_routes_identical_symbolic_gram():
    system, lams = el.form_system("gram")
    routes = el.route_eliminants(system, lams, methods=("dixon", "sylvester", "grunert"))
    el.proportionality(routes, L1)
    g = systems.gram
    assert sp.expand(routes["sylvester"].extraneous - g(2, 2) ** 2 * g(3, 3) ** 2) == 0
    assert sp.expand(routes["dixon"].extraneous + 2 * g(2, 3) * g(2, 2) ** 3 * g(3, 3) ** 3) == 0


@pytest.mark.slow
def test_eliminant_is_even_octic():
    for form in ("gram", "cosine"):
        e = el.eliminant(form)
        assert e.degree() == 8 and all(m[0] % 2 == 0 for m in e.monoms())
        assert len(el.eliminant_coefficients(form)) == 5


@pytest.mark.slow
def test_symbolic_lex_basis_shape_and_specialisation():
    system, lams = el.form_system("cosine")
    basis = groebner.symbolic_lex_basis(system, lams)
    shp = groebner.shape(list(basis.elements), lams)
    assert shp.even_eliminant and shp.odd_back_substitution
    assert shp.eliminant == el.eliminant("cosine")
    # specialise to a rational instance: it must be sympy's own lex basis of that instance
    r = sp.Rational
    sub = {
        systems.COS[(1, 2)]: r(1, 3),
        systems.COS[(2, 3)]: r(2, 7),
        systems.COS[(3, 1)]: r(-1, 5),
    }
    sub |= {systems.Q[(1, 2)]: 3, systems.Q[(2, 3)]: r(5, 2), systems.Q[(3, 1)]: 4}
    direct = groebner.lex_basis(tuple(f.xreplace(sub) for f in system), lams)
    ours = [sp.Poly(e.xreplace(sub), S3, S2, S1) for e in basis.elements]
    ours = sorted((p.monic().as_expr() for p in ours), key=str)
    assert sorted((sp.Poly(g, S3, S2, S1).monic().as_expr() for g in direct.exprs), key=str) == ours


@pytest.mark.slow
def test_gram_lex_basis_specialises_to_sympys_instance_basis():
    basis = groebner.gram_lex_basis()
    for seed in (2,):  # (one instance basis costs about a minute of sympy)
        c, vals = _values(seed)
        gv = systems.instance_gram(vals)
        shp = groebner.shape(
            groebner.lex_basis(systems.instance_system(vals), systems.LAMBDAS).exprs,
            systems.LAMBDAS,
        )
        assert sp.expand(basis[L2].xreplace(gv) - shp.lam2) == 0
        assert sp.expand(basis[L3].xreplace(gv) - shp.lam3) == 0
        assert basis[L2].xreplace(gv).subs(L1, c.scales[0]) == c.scales[1]


@pytest.mark.needs("singular")
def test_symbolic_eliminant_matches_singular(tmp_path):
    names = {systems.COS[p]: f"c{p[0]}{p[1]}" for p in systems.Q} | {
        systems.Q[p]: f"q{p[0]}{p[1]}" for p in systems.Q
    }
    names |= {S1: "s1", S2: "s2", S3: "s3"}
    system = [
        str(f.xreplace({k: sp.Symbol(v) for k, v in names.items()}))
        for f in el.form_system("cosine")[0]
    ]
    out = tmp_path / "g.txt"
    script = (
        "ring r=(0,c12,c23,c31,q12,q23,q31),(s3,s2,s1),lp;\n"
        f"ideal I={','.join(s.replace('**', '^') for s in system)};\n"
        f'ideal G=std(I); write(":w {out}", G[1]); quit;\n'
    )
    subprocess.run(["Singular", "-q"], input=script, text=True, check=True, timeout=60)
    sing = sp.sympify(out.read_text().strip().rstrip(","))
    ours = el.eliminant("cosine").as_expr().xreplace({k: sp.Symbol(v) for k, v in names.items()})
    s1 = sp.Symbol("s1")
    assert ratio_if_proportional(sp.Poly(sing, s1), sp.Poly(ours, s1), s1) is not None


# --- exact instances ---------------------------------------------------------------------------


@pytest.mark.slow
def test_true_lambda1_is_root_on_100_instances():
    coeffs = el.eliminant_coefficients("gram")
    back = el.back_substitution("gram")
    t = sp.Symbol("t")
    quartic = sum(c * t ** (4 - k) for k, c in enumerate(coeffs))
    for seed in range(100):
        c, vals = _values(seed)
        g = systems.instance_gram(vals)
        l1, l2, l3 = c.scales
        assert quartic.xreplace(g).subs(t, l1**2) == 0, seed
        lam3 = back[L3].xreplace(g).subs(L1, l1)
        assert lam3 == l3, seed
        assert back[L2].xreplace(g).subs({L1: l1, L3: l3}) == l2, seed


@pytest.mark.parametrize("seed", [0, 1, 2, 3, 4])
@pytest.mark.slow
def test_four_routes_identical_on_instances(seed):
    c, vals = _values(seed)
    outs = {m: el.instance_eliminant(m, vals) for m in el.METHODS}
    assert len({tuple(v) for v in outs.values()}) == 1
    assert sp.Poly(outs["sylvester"], L1).eval(c.scales[0]) == 0
    # the KSY code path gives the same eliminant where the Dixon matrix is regular
    system = systems.instance_system(vals)
    ksy = resultants.dixon_eliminant(system, systems.LAMBDAS, ksy=True)
    assert ratio_if_proportional(
        ksy.eliminant, resultants.sylvester_eliminant(system, systems.LAMBDAS).eliminant, L1
    )


def test_ksy_on_singular_dixon_matrix_of_degenerate_data():
    # points 2 and 3 coincide (d23 = 0) on one ray (cos γ23 = 1): a curve of solutions
    c, q = systems.COS, systems.Q
    sub = {c[(1, 2)]: 0, c[(2, 3)]: 1, c[(3, 1)]: 0, q[(1, 2)]: 1, q[(2, 3)]: 0, q[(3, 1)]: 1}
    system = tuple(f.xreplace(sub) for f in systems.cosine_system())
    m = resultants.dixon_matrix(system, (S1, S2, S3))
    assert m.shape == (5, 5) and m.det() == 0
    assert not groebner.lex_basis(system, (S1, S2, S3)).is_zero_dimensional
    # the KSY operator would be S1² − 1, which is no eliminant: every route refuses
    with pytest.raises(ValueError, match="curve"):
        resultants.dixon_eliminant(system, (S1, S2, S3))
    with pytest.raises(ValueError, match="curve"):
        groebner.groebner_eliminant(system, (S1, S2, S3))
    sub[c[(1, 2)]] = sub[c[(3, 1)]] = sp.Rational(1, 2)  # (here sympy's KSY gives nan)
    with pytest.raises(ValueError, match="curve"):
        resultants.dixon_eliminant(
            tuple(f.xreplace(sub) for f in systems.cosine_system()), (S1, S2, S3)
        )


def test_every_route_counts_solutions_with_their_multiplicity():
    # rays at right angles (g_ij = 0), equal sides: λ_i² = 1 for all eight solutions, so
    # λ1 = ±1 four times each. The lex basis's univariate element is λ1² − 1 (its minimal
    # polynomial); the routes all give (λ1² − 1)⁴, the groebner route as the characteristic
    # polynomial of multiplication by λ1 on the quotient ring.
    values = {systems.gram(i, j): sp.Integer(3 if i == j else 0) for (i, j) in systems.GRAM}
    values |= {systems.D[p]: sp.Integer(6) for p in systems.D}
    system = tuple(sp.expand(f.xreplace(values)) for f in systems.gram_system())
    lex = groebner.lex_basis(system, systems.LAMBDAS)
    assert [g for g in lex.exprs if g.free_symbols <= {L1}] == [L1**2 - 1]
    want = sp.Poly((L1**2 - 1) ** 4, L1)
    for name in el.METHODS:
        route = el.ROUTES[name](system, systems.LAMBDAS)
        assert ratio_if_proportional(route.eliminant, want, L1) is not None, name
    assert len(groebner.standard_monomials(lex)) == 8


def test_lex_basis_shape_on_instance():
    c, vals = _values(11)
    basis = groebner.lex_basis(systems.instance_system(vals), systems.LAMBDAS)
    shp = groebner.shape(basis.exprs, systems.LAMBDAS)
    assert shp.eliminant.degree() == 8 and shp.even_eliminant and shp.odd_back_substitution
    assert shp.lam2.subs(L1, c.scales[0]) == c.scales[1]
    assert shp.lam3.subs(L1, c.scales[0]) == c.scales[2]


# --- solutions ---------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("centre", "positive", "mults", "k"),
    [
        ((-2, -6, 6), 4, (1, 1, 1, 1), 0),
        ((8, 8, 6), 2, (1, 1), 0),
        ((-4, 3, 4), 2, (2, 1), 0),  # on the danger cylinder: the true λ1 is a double root
        ((-9, 10, 6), 2, (1, 1), 1),  # two solutions share λ1: separated by w = λ1 + λ2 + λ3
        ((4, 3, 6), 2, (1, 2), 1),  # both at once
    ],
)
def test_solution_counts_exact_and_mpmath(centre, positive, mults, k):
    vals = solutions.instance(centre)
    sol = solutions.positive_solutions(vals)
    assert sol.positive == positive
    assert sol.parametrisation.k == k
    assert sorted(sol.multiplicities) == sorted(mults)
    assert solutions.positive_solutions_mpmath(vals) == positive
    assert any(max(abs(a - centre[2]) for a in s) < 1e-12 for s in sol.approx)  # true λ = h


@pytest.mark.slow
def test_count_map_matches_exact_counts():
    xs = np.array([-2.0, 0.0, 2.0, 8.0])
    ys = np.array([-6.0, -2.0, 4.0])
    counts = solutions.count_map(xs, ys, 6.0)
    for iy, yv in enumerate(ys):
        for ix, xv in enumerate(xs):
            exact = solutions.positive_solutions(solutions.instance((int(xv), int(yv), 6)))
            assert counts[iy, ix] == exact.positive, (xv, yv)


#: centres X0, Y0 in −10, −7.5, …, 10 (multiples of 1/2: exact as fractions)
GRID = np.linspace(-10, 10, 9)


@pytest.mark.parametrize("h", [6.0, 3.0])
@pytest.mark.slow
def test_count_map_on_a_grid_equals_the_exact_counts(h):
    # (the counts of the hand-typed numpy system count_map used before it was lambdified from
    # the derived one were the same on these grids)
    counts = solutions.count_map(GRID, GRID, h)
    for iy, yv in enumerate(GRID):
        for ix, xv in enumerate(GRID):
            centre = (Fraction(xv), Fraction(yv), Fraction(h))
            exact = solutions.positive_solutions(solutions.instance(centre)).positive
            assert counts[iy, ix] == exact, (xv, yv, h)


def _hand_typed_cosine(s, cos, q):
    """The law-of-cosines residual and Jacobian as count_map's numpy code spelled them out."""
    (a, b, e), (c12, c23, c31) = s, cos
    residual = [
        a * a + b * b - 2 * c12 * a * b - q[0],
        b * b + e * e - 2 * c23 * b * e - q[1],
        e * e + a * a - 2 * c31 * e * a - q[2],
    ]
    jacobian = [
        [2 * a - 2 * c12 * b, 2 * b - 2 * c12 * a, 0],
        [0, 2 * b - 2 * c23 * e, 2 * e - 2 * c23 * b],
        [2 * a - 2 * c31 * e, 0, 2 * e - 2 * c31 * a],
    ]
    return residual, jacobian


@pytest.mark.parametrize("seed", range(4))
def test_lambdified_cosine_system_equals_hand_typed(seed):
    rng = np.random.default_rng(seed)

    def fractions(n):
        return tuple(Fraction(int(p), int(q)) for p, q in rng.integers(1, 50, (n, 2)))

    s, cos, q = fractions(3), tuple(c - 1 for c in fractions(3)), fractions(3)
    residual, jacobian = solutions.cosine_numeric()
    got_r, got_j = residual(s, cos, q), jacobian(s, cos, q)
    want_r, want_j = _hand_typed_cosine(s, cos, q)
    assert got_r == want_r and got_j == want_j
    # exact arithmetic throughout (no float crept in), and not trivially zero
    assert all(isinstance(v, Fraction | int) for v in [*got_r, *(e for row in got_j for e in row)])
    assert any(v != 0 for v in got_r)


def test_double_root_lies_on_danger_cylinder():
    (ux, uy), radius = solutions.danger_circle()
    assert (ux, uy) == (0.0, 0.0) and radius == 5.0  # so the centre (−4, 3, 4) is on it
    e = solutions.primitive_eliminant(solutions.instance((-4, 3, 4)))
    assert sp.rem(e.as_expr(), (L1 - 4) ** 2, L1) == 0  # true λ1 = 4 is a double root


@pytest.mark.parametrize("seed", range(8))
def test_counts_agree_with_mpmath_random(seed):
    _, vals = _values(seed)
    sol = solutions.positive_solutions(vals)
    assert sol.positive >= 1
    assert solutions.positive_solutions_mpmath(vals) == sol.positive


# --- CLI ---------------------------------------------------------------------------------------


def _run(*args: str):
    return subprocess.run(
        [sys.executable, "-m", "derivations", "eliminate", *args],
        capture_output=True,
        text=True,
        timeout=120,
    )


@pytest.mark.slow
def test_cli_example_exact():
    res = _run("--method", "sylvester", "--points", str(EXAMPLE))
    assert res.returncode == 0, res.stderr
    out = json.loads(res.stdout)
    assert set(out) == {"variable", "degree", "coefficients"}
    assert out["variable"] == "lambda1" and out["degree"] == 8
    coeffs = [Fraction(c) for c in out["coefficients"]]
    assert coeffs[0] == 1 and all(isinstance(c, str) for c in out["coefficients"])
    c = rational_configuration(7)  # the example file is this configuration
    l1 = Fraction(int(c.scales[0].p), int(c.scales[0].q))
    assert sum(k * l1 ** (8 - i) for i, k in enumerate(coeffs)) == 0


@pytest.mark.slow
def test_cli_methods_agree_and_decimals_exact(tmp_path):
    from derivations import eliminate_cli

    data = json.loads(EXAMPLE.read_text())
    outs = set()
    for m in el.METHODS:
        res = _run("--method", m, "--points", str(EXAMPLE))
        assert res.returncode == 0, res.stderr
        outs.add(res.stdout)
    assert len(outs) == 1
    # decimals are read exactly: "0.1" is 1/10
    data["camera_constant"] = "37.75"
    p = tmp_path / "dec.json"
    p.write_text(json.dumps(data))
    assert eliminate_cli.read_points(str(p))[2] == Fraction(151, 4)


BAD = {
    "not json": "{",
    "not an object": "[1, 2]",
    "missing key": {"image": [[0, 0]] * 3, "object": [[0, 0, 0]] * 3},
    "unknown key": {"extra": 1},
    "wrong shape": {"image": [[0, 0]] * 2},
    "non-numeric": {"image": [["a", 0], [1, 2], [3, 4]]},
    "json float": {"camera_constant": 0.5},
    "zero denominator": {"camera_constant": "1/0"},
    "coincident": {"object": [[0, 0, 0], [0, 0, 0], [1, 2, 3]]},
    "collinear": {"object": [[0, 0, 0], [1, 1, 1], [2, 2, 2]]},
    "zero camera constant": {"camera_constant": 0},
    "negative camera constant": {"camera_constant": "-3/2"},
    "boolean": {"camera_constant": True},
    "too large exponent": {"camera_constant": "1e400"},
    "too large integer": {"camera_constant": 10**101},
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_cli_bad_input(case, tmp_path):
    base = json.loads(EXAMPLE.read_text())
    bad = BAD[case]
    p = tmp_path / "bad.json"
    if isinstance(bad, str):
        p.write_text(bad)
    else:
        if case == "missing key":
            data = dict(base)
            del data["camera_constant"]
        else:
            data = {**base, **bad}
        p.write_text(json.dumps(data))
    res = _run("--method", "dixon", "--points", str(p))
    assert res.returncode == 2
    assert res.stdout == ""
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), res.stderr
    assert "Traceback" not in res.stderr


@pytest.mark.slow
def test_cli_degenerate_image_lowers_the_degree(tmp_path):
    # image points 1 and 2 equal: one ray through two object points; the leading coefficient of
    # the octic vanishes and the exact eliminant is a quartic in λ1 (said in the docstring)
    data = json.loads(EXAMPLE.read_text())
    data["image"][1] = data["image"][0]
    p = tmp_path / "same_ray.json"
    p.write_text(json.dumps(data))
    outs = {_run("--method", m, "--points", str(p)).stdout for m in ("sylvester", "grunert")}
    assert len(outs) == 1
    assert json.loads(outs.pop())["degree"] == 4


def test_cli_missing_file_and_bad_method(tmp_path):
    res = _run("--method", "groebner", "--points", str(tmp_path / "absent.json"))
    assert res.returncode == 2 and len(res.stderr.strip().splitlines()) == 1
    assert "Traceback" not in res.stderr
    res = _run("--method", "newton", "--points", str(EXAMPLE))
    assert res.returncode == 2 and "Traceback" not in res.stderr
