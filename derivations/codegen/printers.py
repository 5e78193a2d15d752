"""The printers of the generated code (numpy and C99) and the formatter of generated Python."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import sympy as sp
from sympy.printing.c import C99CodePrinter
from sympy.printing.pycode import PythonCodePrinter

from derivations.codegen.names import ROOT


def _int_pow(printer, expr: sp.Pow) -> str | None:
    """x**n for small integers n as repeated multiplication (faster and exact in numpy/C)."""
    base, exp = expr.as_base_exp()
    if exp.is_Integer and 1 <= abs(int(exp)) <= 8:
        b = printer.parenthesize(base, sp.printing.precedence.PRECEDENCE["Mul"] + 1)
        n = abs(int(exp))
        # parenthesised: the Mul printer may put this power after a "/" (x/(b*b), not x/b*b)
        prod = b if n == 1 else "(" + "*".join([b] * n) + ")"
        return prod if exp > 0 else f"1.0/{prod}"
    return None


class _PowPrinter:
    """Integer powers as products, square roots by name; any other power is refused."""

    SQRT = "sqrt"

    def _print_Pow(self, expr, rational=False):
        out = _int_pow(self, expr)
        if out is not None:
            return out
        if expr.exp == sp.S.Half:
            return f"{self.SQRT}({self._print(expr.base)})"
        if expr.exp == -sp.S.Half:
            return f"1.0/{self.SQRT}({self._print(expr.base)})"
        raise ValueError(f"unsupported power {expr}")


class NumpyPrinter(_PowPrinter, PythonCodePrinter):
    SQRT = "np.sqrt"

    def _print_Rational(self, expr):
        return f"{float(expr.p)!r}/{float(expr.q)!r}" if expr.q != 1 else f"{float(expr.p)!r}"

    def _print_Integer(self, expr):
        return f"{float(expr)!r}"


class CPrinter(_PowPrinter, C99CodePrinter):
    def _print_Integer(self, expr):
        return f"{float(expr)!r}"


def ruff_format(text: str, path: Path) -> str:
    """The project's formatter (ruff, pinned in environment.txt) applied to generated Python."""
    out = subprocess.run(
        [sys.executable, "-m", "ruff", "format", "--stdin-filename", str(path), "-"],
        input=text,
        capture_output=True,
        text=True,
        cwd=ROOT,
        check=False,
    )
    if out.returncode != 0:
        raise RuntimeError(f"ruff format failed on generated {path.name}: {out.stderr}")
    return out.stdout
