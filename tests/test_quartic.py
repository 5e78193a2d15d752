"""resection.quartic (the closed-form roots of the eliminant of eq. 12, not polished): real
roots against mpmath at 50 digits on the same float64 coefficients, the near-real pairs, the
reversed polynomial, and what gives no roots."""

from __future__ import annotations

import mpmath as mp
import numpy as np
import pytest

from resection.quartic import cubic_largest_root, quartic_roots


def _reference_real_roots(coefficients: np.ndarray) -> list[float]:
    """Real roots of the float64 quartic e4 u⁴ + … + e0, by mpmath at 50 digits."""
    with mp.workdps(50):
        roots = mp.polyroots([mp.mpf(float(c)) for c in coefficients], maxsteps=200, extraprec=200)
        return [float(r.real) for r in roots if abs(r.imag) <= mp.mpf(10) ** -30 * (1 + abs(r))]


def _ours(coefficients: np.ndarray) -> np.ndarray:
    u, ok = quartic_roots(*coefficients)
    return u[ok]


@pytest.mark.parametrize("seed", range(4))
@pytest.mark.slow
def test_separated_real_roots_match_mpmath(seed: int) -> None:
    rng = np.random.default_rng(seed)
    worst = 0.0
    for _ in range(200):
        real = rng.uniform(0.2, 3.0, size=int(rng.integers(1, 3)) * 2)  # 2 or 4 real roots
        real.sort()
        if np.min(np.diff(real)) < 0.05:  # separated roots only; clusters below
            continue
        pair = [] if real.size == 4 else [complex(1.0, 0.7), complex(1.0, -0.7)]
        e = np.real(np.poly(list(real) + pair)) * rng.uniform(0.5, 2.0)
        ref = _reference_real_roots(e)
        ours = _ours(e)
        assert len(ours) == len(ref), (e, ours, ref)
        for r in ref:
            err = np.min(np.abs(ours - r)) / abs(r)
            worst = max(worst, err)
    assert worst < 1e-10  # closed form only: the Newton steps on eq. 12 polish the solver's λ


def test_near_double_root_gives_both_starts() -> None:
    # roots 1 ± 1e-9 (and 2, 3): rounding of the coefficients may make the close pair complex;
    # either way two candidates must come back near 1, for the solver's Newton steps
    e = np.real(np.poly([1.0 - 1e-9, 1.0 + 1e-9, 2.0, 3.0]))
    ours = _ours(e)
    near_one = ours[np.abs(ours - 1.0) < 1e-6]
    assert near_one.size == 2
    assert np.all(
        np.abs(ours[np.abs(ours - 1.0) >= 1e-6][:, None] - [2.0, 3.0]).min(axis=0) < 1e-12
    )


def test_complex_pair_far_from_real_is_not_a_candidate() -> None:
    e = np.real(np.poly([1.0, 2.0, complex(0.5, 2.0), complex(0.5, -2.0)]))
    ours = np.sort(_ours(e))
    assert np.allclose(ours, [1.0, 2.0], rtol=1e-12)


def test_vanishing_leading_coefficient_uses_the_reversed_polynomial() -> None:
    # 1e-14 u⁴ + (u − 0.5)(u − 1.5)(u − 2.5): one root near −1e14; Ferrari on the monic form
    # would lose the three ordinary roots
    quartic = np.concatenate([[1e-14], np.poly([0.5, 1.5, 2.5])])
    ref = sorted(r for r in _reference_real_roots(quartic) if abs(r) < 10)
    ours = _ours(quartic)
    assert len(ref) == 3
    for r in ref:
        assert np.min(np.abs(ours - r)) < 1e-9 * abs(r)


@pytest.mark.parametrize(
    "e",
    [
        [np.nan, 1.0, 2.0, 3.0, 4.0],
        [1.0, np.inf, 2.0, 3.0, 4.0],
        [0.0, 0.0, 0.0, 0.0, 0.0],
        [1.0, 0.0, 2.0, 0.0, 1.0],  # (u² + 1)²: no real root, the pair is far from real
    ],
)
def test_no_roots(e: list[float]) -> None:
    assert _ours(np.array(e)).size == 0


def test_cubic_largest_root_both_branches() -> None:
    # three real roots (trigonometric branch) and one real root (Cardano branch)
    for roots, largest in (([-2.0, 0.5, 3.0], 3.0), ([1.5, complex(-1, 2), complex(-1, -2)], 1.5)):
        _, b, c, d = np.real(np.poly(roots))
        assert abs(cubic_largest_root(np.array(b), np.array(c), np.array(d)) - largest) < 1e-13
