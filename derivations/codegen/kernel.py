"""The kernel spec: one solver stage as named inputs and derived output expressions, reduced
by common-subexpression elimination (``sympy.cse``, temporaries ``_tmpN``)."""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache

import sympy as sp

from derivations.codegen.names import clean

Steps = tuple[tuple[sp.Symbol, sp.Expr], ...]


@dataclass(frozen=True)
class Kernel:
    """A generated function ``name(inputs) -> outputs``, documented by ``summary`` and the
    ``equations`` its expressions are derived from."""

    name: str
    summary: str
    equations: str
    inputs: tuple[sp.Symbol, ...]
    outputs: tuple[tuple[str, sp.Expr], ...]
    #: Emitted into the C export too (False: numpy only, e.g. the Cayley route of eqs. 13-15)
    in_c: bool = True
    #: Named intermediate values, evaluated in this order before the outputs and kept as
    #: derived (no CSE): for a stage whose rounding is fixed by its form (a sum of products
    #: formed once), not by sympy's choice of temporaries.
    steps: Steps = ()

    @property
    def input_names(self) -> list[str]:
        return [clean(v) for v in self.inputs]

    @property
    def output_names(self) -> list[str]:
        return [n for n, _ in self.outputs]

    @cache  # noqa: B019 — kernels are module-level singletons
    def cse(self) -> tuple[list[tuple[sp.Symbol, sp.Expr]], list[sp.Expr]]:
        """(temporaries, outputs) in the printable input symbols."""
        rename = {v: sp.Symbol(clean(v), real=True) for v in self.inputs}
        exprs = [sp.sympify(e).xreplace(rename) for _, e in self.outputs]
        if self.steps:
            return [(sym, e.xreplace(rename)) for sym, e in self.steps], exprs
        # sympy's plain and "basic" CSE; keep whichever needs fewer operations (deterministic)
        best = None
        for opt in (None, "basic"):
            tmps = sp.numbered_symbols("_tmp")
            reps, reduced = sp.cse(exprs, symbols=tmps, optimizations=opt, order="canonical")
            ops = sum(sp.count_ops(e) for _, e in reps) + sum(sp.count_ops(e) for e in reduced)
            if best is None or ops < best[0]:
                best = (ops, reps, reduced)
        return best[1], best[2]

    @property
    def op_count(self) -> int:
        """sympy.count_ops of the temporaries and outputs (after CSE)."""
        reps, reduced = self.cse()
        return int(sum(sp.count_ops(e) for _, e in reps) + sum(sp.count_ops(e) for e in reduced))
