"""The generator: committed generated code is up to date, deterministic, and evaluates the
derived expressions (checked on exact rational configurations of eq. 1)."""

from __future__ import annotations

import hashlib
import os
import subprocess
import sys

import numpy as np
import pytest
import sympy as sp

from derivations import codegen
from derivations import symbols as s
from derivations.configurations import rational_configuration
from resection._generated import kernels as k

SEEDS = (0, 1, 2, 3, 4)


def test_committed_generated_code_is_up_to_date() -> None:
    # compare-or-update (SymForce style): regenerate in memory, compare with the files
    changed = codegen.generate(update=False)
    assert changed == [], f"regenerate with `python -m derivations`: {changed}"


def test_generation_is_byte_identical_across_hash_seeds() -> None:
    digest = {p.name: hashlib.sha256(t.encode()).hexdigest() for p, t in codegen.outputs().items()}
    script = (
        "import hashlib, json; from derivations import codegen; "
        "print(json.dumps({p.name: hashlib.sha256(t.encode()).hexdigest() "
        "for p, t in codegen.outputs().items()}))"
    )
    env = {**os.environ, "PYTHONHASHSEED": "12345"}
    out = subprocess.run(
        [sys.executable, "-c", script], capture_output=True, text=True, env=env, check=True
    )
    import json

    assert json.loads(out.stdout) == digest


def test_headers_name_generator_equations_and_sympy() -> None:
    for path, text in codegen.outputs().items():
        head = text[:1500]
        assert "derivations.codegen" in head, path
        assert f"sympy {sp.__version__}" in head, path
        assert "DO NOT EDIT" in head, path
        if path.name != "classical.py":  # the collinearity kernel of issue 8 cites eq. 1
            assert "12 (scale factors)" in head, path
    header = codegen.c_header()
    for kern in codegen.kernels():  # the C header lists exactly the kernels emitted into C
        listed = f"{kern.name:<20s} {kern.op_count:5d} ops" in header
        assert listed == kern.in_c, kern.name
        assert (f"static void {kern.name}(" in codegen.c_source()) == kern.in_c, kern.name
    # the C API is exactly the one in the brief
    assert (
        "int resection_p3p(const double image[3][2], const double object[3][3], "
        "double camera_constant,\n                  double rotation[4][3][3], double centre[4][3]);"
    ) in header


def test_cse_temporaries_are_used() -> None:
    text = codegen.numpy_source()
    assert "_tmp0 = " in text and "_tmp10 = " in text
    csrc = codegen.c_source()
    assert "const double _tmp0 = " in csrc
    assert "malloc" not in csrc and "static double " not in csrc.split("hand-written driver")[0]


def _config_values(seed: int):
    cfg = rational_configuration(seed)
    sub = cfg.substitution()
    return cfg, sub, {sym: float(val) for sym, val in sub.items()}


@pytest.mark.parametrize("seed", SEEDS)
def test_kernels_reproduce_an_exact_configuration(seed: int) -> None:
    cfg, _, f = _config_values(seed)
    data = [f[s.x[i]] if j == 0 else f[s.y[i]] for i in (1, 2, 3) for j in (0, 1)]
    data.append(f[s.z])
    for p in s.PAIRS:
        data += [f[s.Xd[p]], f[s.Yd[p]], f[s.Zd[p]]]
    gd = k.scale_system(*data)
    lam = [float(v) for v in cfg.scales]
    # eq. 12 holds at the true λ
    res = k.scale_residual(*gd, *lam)
    assert max(abs(r) for r in res) <= 1e-12 * max(gd[6:9])
    # the true root (v = λ3/λ1 for Grunert's quartic) is a root of the eliminant, and
    # back-substitution returns the true λ
    e = k.eliminant(*gd)
    assert codegen.ELIMINANT == "grunert"
    u = lam[2] / lam[0]
    value = sum(c * u ** (4 - n) for n, c in enumerate(e))
    assert abs(value) <= 1e-11 * sum(abs(c * u ** (4 - n)) for n, c in enumerate(e))
    back = k.back_substitution(*gd, u)
    assert np.allclose(back, lam, rtol=1e-10)
    # normal equations solved give the true Cayley parameters (the system is consistent)
    nm = k.normal_equations(*data, *lam)
    *abc, det = k.cayley_parameters(*nm)
    assert det > 0
    assert np.allclose(abc, [float(v) for v in cfg.cayley], rtol=1e-10, atol=1e-12)
    # rotation and eq. 16 centre per point
    pts = [f[v] for i in (1, 2, 3) for v in (s.X[i], s.Y[i], s.Z[i])]
    img = [f[v] for i in (1, 2, 3) for v in (s.x[i], s.y[i])]
    out = k.pose(*abc, *lam, *pts, *img, f[s.z])
    rot = np.array(out[:9]).reshape(3, 3)
    assert np.allclose(rot, np.array(cfg.rotation, dtype=float), atol=1e-12)
    centre = np.array(out[9:]).reshape(3, 3)
    assert np.allclose(centre, np.array([float(v) for v in cfg.centre])[None], rtol=1e-10)


def test_newton_step_is_exact_for_a_linear_model() -> None:
    # the generated step is J⁻¹F of eq. 12: check against numpy's solve on a perturbed point
    cfg, _, f = _config_values(7)
    data = [f[s.x[i]] if j == 0 else f[s.y[i]] for i in (1, 2, 3) for j in (0, 1)]
    data.append(f[s.z])
    for p in s.PAIRS:
        data += [f[s.Xd[p]], f[s.Yd[p]], f[s.Zd[p]]]
    gd = k.scale_system(*data)
    lam = np.array([float(v) for v in cfg.scales]) * (1 + 1e-3 * np.array([1.0, -2.0, 0.5]))
    g11, g22, g33, g12, g23, g31 = gd[:6]
    l1, l2, l3 = lam
    jac = 2 * np.array(
        [
            [g11 * l1 - g12 * l2, g22 * l2 - g12 * l1, 0.0],
            [0.0, g22 * l2 - g23 * l3, g33 * l3 - g23 * l2],
            [g11 * l1 - g31 * l3, 0.0, g33 * l3 - g31 * l1],
        ]
    )
    fval = np.array(k.scale_residual(*gd, *lam))
    assert np.allclose(k.newton_step(*gd, *lam), np.linalg.solve(jac, fval), rtol=1e-9)


@pytest.mark.parametrize("route", ["grunert", "canonical"])
@pytest.mark.parametrize("seed", SEEDS[:3])
def test_both_eliminants_hold_exactly_at_a_rational_configuration(route: str, seed: int) -> None:
    """Each eliminant the generator can use (ELIMINANT, see its note) vanishes at the true root
    of an exact rational configuration, and its back-substitution returns the true λ exactly
    (exact arithmetic: sympy rationals, no tolerance)."""
    cfg = rational_configuration(seed)
    values, _ = codegen.scale_system()
    gd = {sym: sp.nsimplify(expr.subs(cfg.substitution())) for sym, expr in values.items()}
    lam = tuple(sp.Rational(v) for v in cfg.scales)
    if route == "grunert":
        elim, root, symbol = codegen._grunert_elimination(), lam[2] / lam[0], codegen.V
    else:
        elim, root, symbol = codegen._imported_elimination(), lam[0] ** 2, codegen.T
    at = {**gd, symbol: root}
    coefficients = [sp.nsimplify(c.subs(gd)) for c in elim.coefficients]
    assert any(c != 0 for c in coefficients)  # a genuine quartic, not the zero polynomial
    assert sum(c * root ** (4 - n) for n, c in enumerate(coefficients)) == 0
    assert tuple(sp.simplify(b.subs(at)) for b in elim.back_substitution) == lam
