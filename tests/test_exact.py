"""The shared exact zero test (derivations.exact.is_zero): decides both ways, refuses what it
cannot decide."""

from __future__ import annotations

import pytest
import sympy as sp

from derivations.cayley import rotation_matrix
from derivations.exact import is_zero
from derivations.symbols import a, b, c

t = sp.Symbol("t", positive=True)


def test_rational_identity_that_expansion_alone_misses():
    e = a / (a + 1) + 1 / (a + 1) - 1
    assert sp.expand(e) != 0  # expand keeps the two fractions apart
    assert is_zero(e)


def test_nonzero_rational_function_is_not_zero():
    assert not is_zero(a / (a + 1) - 1)
    assert not is_zero(sp.Matrix([0, a**2 - b**2 - (a - b) * (a + b) + c]))


def test_matrix_identity_of_eq_2():
    r = rotation_matrix()
    assert is_zero(r.T * r - sp.eye(3))
    assert not is_zero(r - sp.eye(3))


def test_radicals_only_when_expansion_settles_it():
    assert is_zero(sp.sqrt(t) * (sp.sqrt(t) + 1) - t - sp.sqrt(t))
    with pytest.raises(ValueError, match="m: not a rational function"):
        is_zero(sp.sqrt(t + 1) - sp.sqrt(t))
    with pytest.raises(ValueError, match="m: not a rational function"):
        is_zero(sp.sin(a) ** 2 + sp.cos(a) ** 2 - 1)  # true, but not decided here


def test_irrational_constants_are_not_decided_by_expansion():
    # both are identically zero; expand alone leaves them non-zero, so a False would be wrong
    with pytest.raises(ValueError, match="m: not a rational function"):
        is_zero(1 / (1 + sp.sqrt(2)) - (sp.sqrt(2) - 1))
    with pytest.raises(ValueError, match="m: not a rational function"):
        is_zero(sp.sin(1) ** 2 + sp.cos(1) ** 2 - 1)
    assert is_zero(sp.sqrt(2) * (a + 1) - sp.sqrt(2) * a - sp.sqrt(2))  # expansion settles it
