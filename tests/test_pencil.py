"""The pencil-of-conics route of eq. 12 (derivations.elimination.pencil): its identities hold
symbolically, its cubic has odd degree, and on exact instances it finds exactly the solutions
the canonical eliminant has (all of them, complex ones included, and nothing else)."""

from __future__ import annotations

import mpmath
import pytest
import sympy as sp

from derivations import scale_factors
from derivations.configurations import rational_configuration
from derivations.elimination import pencil, resultants, systems

L1, L2, L3 = systems.LAMBDAS
DIGITS = 50


def _squares_of_eliminant_roots(system) -> list[mpmath.mpc]:
    """λ1² at the roots of the canonical eliminant (Sylvester's) of ``system``, each once."""
    route = resultants.sylvester_eliminant(system, systems.LAMBDAS)
    coefficients = [sp.Rational(c) for c in route.eliminant.all_coeffs()]
    with mpmath.workdps(DIGITS + 30):
        mp = [mpmath.mpf(int(c.p)) / int(c.q) for c in coefficients]
        roots = mpmath.polyroots(mp, maxsteps=400, extraprec=6 * DIGITS)
        squares = sorted((r * r for r in roots), key=lambda v: (mpmath.re(v), mpmath.im(v)))
    return squares[::2]  # the roots come in pairs ±λ1 with one square


def _assert_same_solutions(system) -> list[tuple[mpmath.mpc, ...]]:
    found = pencil.solve_instance(system, systems.LAMBDAS, DIGITS)
    assert len(found) == 4
    with mpmath.workdps(DIGITS + 10):
        mine = sorted((lam[0] ** 2 for lam in found), key=lambda v: (mpmath.re(v), mpmath.im(v)))
        theirs = _squares_of_eliminant_roots(system)
        scale = max(abs(v) for v in theirs)
        assert max(abs(a - b) for a, b in zip(mine, theirs, strict=True)) < 1e-40 * scale
        # every found λ solves eq. 12 itself
        for lam in found:
            for f in system:
                value = sp.lambdify(systems.LAMBDAS, f, "mpmath")(*lam)
                assert abs(value) < 1e-40 * scale
    return found


def test_the_conics_are_combinations_of_eq12_in_every_form() -> None:
    assert pencil.pencil_identities(systems.gram_system(), systems.LAMBDAS)


@pytest.mark.slow
def test_the_conics_are_combinations_of_the_derived_eq12_in_coordinates() -> None:
    assert pencil.pencil_identities(scale_factors.scale_factor_system(), systems.LAMBDAS)


def test_the_cubic_is_det_of_the_pencil_with_det_c2_leading() -> None:
    cubic = pencil.gram_pencil_cubic()
    c1, c2 = pencil.pencil(systems.gram_system(), systems.LAMBDAS)
    assert pencil.cubic_has_odd_degree()
    assert sp.expand(cubic.LC() - c2.det()) == 0
    assert sp.expand(cubic.eval(0) - c1.det()) == 0


@pytest.mark.parametrize("seed", range(8))
def test_same_solutions_as_the_eliminant_on_rational_instances(seed: int) -> None:
    c = rational_configuration(seed)
    values = systems.instance_values(c.image, c.objects, c.camera_constant)
    system = systems.instance_system(values)
    assert pencil.route_is_exact(system, systems.LAMBDAS)
    found = _assert_same_solutions(system)
    # the configuration's own scale factors are among them (up to the sign of the pair)
    error = min(
        max(abs(abs(lam[k]) - c.scales[k]) for k in range(3)) for lam in found if lam[0] != 0
    )
    assert error < 1e-40 * max(c.scales)


def test_where_det_c2_vanishes_c2_is_the_singular_member() -> None:
    # points 1 and 3 mirror images about 2 (g11 = g33, g12 = g23, D12 = D23): det C2 = 0
    g = {(1, 1): 2, (2, 2): 3, (3, 3): 2, (1, 2): 1, (2, 3): 1, (3, 1): sp.Rational(1, 2)}
    values = {systems.gram(*k): sp.Integer(v) for k, v in g.items()}
    values |= {systems.D[(1, 2)]: 5, systems.D[(2, 3)]: 5, systems.D[(3, 1)]: 7}
    system = tuple(sp.expand(f.xreplace(values)) for f in systems.gram_system())
    assert pencil.pencil_cubic(system, systems.LAMBDAS).degree() < 3
    assert pencil.route_is_exact(system, systems.LAMBDAS)
    _assert_same_solutions(system)


def test_coincident_object_points_are_not_called_exact() -> None:
    # D12 = 0 (points 1 and 2 coincide): f12 no longer fixes the scale
    values = {systems.gram(i, j): sp.Integer(2 if i == j else 1) for (i, j) in systems.GRAM}
    values |= {systems.D[(1, 2)]: 0, systems.D[(2, 3)]: 3, systems.D[(3, 1)]: 3}
    system = tuple(sp.expand(f.xreplace(values)) for f in systems.gram_system())
    assert not pencil.route_is_exact(system, systems.LAMBDAS)


def test_a_form_that_is_not_eq12_is_refused() -> None:
    with pytest.raises(ValueError, match="quadratic form"):
        pencil.conic_matrices((L1**3 - 1, L2**2 - 1, L3**2 - 1), systems.LAMBDAS)
