"""The numpy backend: kernels as vectorised functions (``_generated/kernels.py``) and the
drivers' shared constants (``_generated/constants.py``)."""

from __future__ import annotations

import textwrap

from derivations.codegen import constants, scale_stages
from derivations.codegen.banner import P3P_SOURCES, banner
from derivations.codegen.catalogue import kernels
from derivations.codegen.kernel import Kernel
from derivations.codegen.names import GENERATED
from derivations.codegen.printers import NumpyPrinter, ruff_format

GENERATOR = "derivations.codegen.numpy_backend"


def numpy_function(k: Kernel, printer: NumpyPrinter) -> list[str]:
    """The lines of one kernel as a numpy function (its CSE temporaries, then its outputs)."""
    reps, reduced = k.cse()
    names = ", ".join(k.output_names)
    out = [f"def {k.name}({', '.join(k.input_names)}):", f'    """{k.summary}.', ""]
    out.append(f"    From {k.equations}.")
    out.append(f"    Returns ({names}); {k.op_count} ops after CSE.")
    out.append('    """')
    out += [f"    {sym} = {printer.doprint(e)}" for sym, e in reps]
    out += [f"    {n} = {printer.doprint(e)}" for (n, _), e in zip(k.outputs, reduced, strict=True)]
    out.append(f"    return ({names},)")
    return out


def numpy_source() -> str:
    """``_generated/kernels.py``: every kernel, broadcasting over any leading shape."""
    p = NumpyPrinter()
    out = ['"""Solver stages generated from the derivation, vectorised over a leading batch axis.']
    out += ["", *banner(GENERATOR, P3P_SOURCES), ""]
    out.append("Each input is a float array (or scalar); all broadcast together; every output has")
    out.append("the broadcast shape. Op counts are sympy.count_ops after CSE.")
    out += ['"""', "", "import numpy as np", ""]
    out.append(f"__all__ = {sorted(k.name for k in kernels())!r}")
    out.append("")
    out.append("#: 0-based index of the scale factor with the fallback of `fallback_scale`.")
    out.append(f"FALLBACK_INDEX = {scale_stages.fallback_index()}")
    for k in kernels():
        out += ["", "", *numpy_function(k, p)]
    return ruff_format("\n".join(out).rstrip() + "\n", GENERATED / "kernels.py")


def constants_source() -> str:
    """``_generated/constants.py``: :data:`derivations.codegen.constants.SOLVER`."""
    out = ['"""Numerical constants of the P3P solver, shared by the numpy and the C driver.', ""]
    out += banner("derivations.codegen.constants", ("The C driver has each as RP3P_<NAME>.",))
    out += ['"""', ""]
    for c in constants.SOLVER:
        out += [*textwrap.wrap(c.doc, 96, initial_indent="#: ", subsequent_indent="#: ")]
        out.append(f"{c.name} = {c.literal}")
    return ruff_format("\n".join(out) + "\n", GENERATED / "constants.py")
