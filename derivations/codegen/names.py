"""Printable symbols of the generated code (the paper's symbols have LaTeX names, X_{12}).

The Gram system of eq. 12 has one symbol set, :mod:`derivations.elimination.systems`
(g_ij, D_ij); :data:`GRAM` and :data:`DIST` are its printable twins (g11 … d31, no
assumptions), and :data:`PRINTABLE` renames the one into the other.
"""

from __future__ import annotations

from pathlib import Path

import sympy as sp

from derivations import difference_form as df
from derivations import symbols as s
from derivations.elimination import systems as es

#: The repository root and the package the generator writes.
ROOT = Path(__file__).resolve().parents[2]
GENERATED = ROOT / "src" / "resection" / "_generated"

I3 = (1, 2, 3)
PAIR_NAMES = tuple(f"{i}{j}" for i, j in s.PAIRS)

#: Gram entries of the image vectors of eq. 1, g_ii = v_i·v_i, g_ij = v_i·v_j, printable.
GRAM = {f"{i}{j}": sp.Symbol(f"g{i}{j}") for i, j in es.GRAM}
#: Squared object distances d_ij = X_ij² + Y_ij² + Z_ij² (right-hand sides of eq. 12).
DIST = {f"{i}{j}": sp.Symbol(f"d{i}{j}") for i, j in es.D}
#: derivations.elimination.systems' Gram and distance symbols ↦ their printable twins.
PRINTABLE: dict[sp.Symbol, sp.Symbol] = {
    **{es.GRAM[p]: GRAM[f"{p[0]}{p[1]}"] for p in es.GRAM},
    **{es.D[p]: DIST[f"{p[0]}{p[1]}"] for p in es.D},
}
#: Generic normal matrix / vector entries.
NM = {k: sp.Symbol(f"n{k}") for k in ("11", "12", "13", "22", "23", "33")}
NV = {k: sp.Symbol(f"m{k}") for k in ("1", "2", "3")}

#: Root variable of the canonical eliminant of derivations.elimination: t = λ1².
T = sp.Symbol("t")
#: Grunert's ratio v = λ3/λ1 (derivations.elimination.grunert).
V = sp.Symbol("v")


def clean(sym: sp.Symbol) -> str:
    """The printable name of a symbol: X_{12} → X12, lambda_1 → lam1, \\Delta x_{12} → dx12."""
    name = sym.name.replace("\\Delta ", "d").replace("_", "").replace("{", "").replace("}", "")
    return name.replace("lambda", "lam")


def data_inputs() -> list[sp.Symbol]:
    """Image coordinates, camera constant and the object differences of eq. 7."""
    out: list[sp.Symbol] = []
    for i in I3:
        out += [s.x[i], s.y[i]]
    out.append(s.z)
    for p in s.PAIRS:
        out += [s.Xd[p], s.Yd[p], s.Zd[p]]
    return out


GRAM_INPUTS = [*GRAM.values(), *DIST.values()]
LAMBDAS = [s.lam[i] for i in I3]
#: Inputs of eq. 12 in eq. 11's form (derivations.difference_form): image coordinates, z,
#: the image differences Δx_ij, Δy_ij and the squared distances D_ij.
SIDE_INPUTS = [v for i in I3 for v in (s.x[i], s.y[i])] + [s.z]
SIDE_INPUTS += [v for p in s.PAIRS for v in (df.dx[p], df.dy[p])]
SIDE_INPUTS += [df.D[p] for p in s.PAIRS]
