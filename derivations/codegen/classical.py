"""Generator of ``src/resection/_generated/classical.py``: the collinearity kernel.

One numpy kernel, ``collinearity``, vectorised over points: for object points given in the
reduced coordinates (ΔX, ΔY, ΔZ) = (X − X0, Y − Y0, Z − Z0) and one rotation it returns the
computed image coordinates (x, y) of the collinearity equations, the scale factor λ = −u₃/z
of eq. 1 (positive in front of the camera) and the 2×6 design matrix
∂(x, y)/∂(X0, Y0, Z0, ω, φ, κ) — all from :mod:`derivations.classical` (derived from eq. 1
with R = R_X(ω) R_Y(φ) R_Z(κ)), put in the reduced coordinates by
:func:`derivations.classical.reduced` after :func:`derivations.classical.reduction_check`
has proved that allowed. Reduced inputs keep the kernel accurate at UTM-sized coordinates (the
derived expressions contain expanded terms like X sin φ − X0 sin φ). The angles enter through
their sines and cosines.

The same kernel, with the rotation R_X(ω) R_Y(φ) R_Z(κ) itself (``opk_rotation``, from
:func:`derivations.classical.opk_rotation`), is printed in C99 as the header
``_generated/c/resection_collinearity.h`` (``static`` functions and their layouts, as in the
P3P export) for the compiled refinement of ``resection.resect`` (``src/resection/_refine_ext.c``).

The printer, CSE, banner and formatting are those of the P3P kernels (imported, not copied).
:func:`outputs` maps each target path to its full text.
"""

from __future__ import annotations

from functools import cache
from pathlib import Path

from derivations import classical as cl
from derivations import symbols as s
from derivations.codegen.banner import banner
from derivations.codegen.c_backend import c_kernel
from derivations.codegen.kernel import Kernel
from derivations.codegen.names import GENERATED
from derivations.codegen.numpy_backend import numpy_function
from derivations.codegen.printers import NumpyPrinter, ruff_format
from derivations.exact import is_zero

TARGET = GENERATED / "classical.py"
TARGET_C = GENERATED / "c" / "resection_collinearity.h"
GENERATOR = "derivations.codegen.classical"

#: Kernel input order: reduced object point X − X0, camera constant, cosines, sines.
INPUTS = (
    *cl.REDUCED,
    s.z,
    *(cl.COS[a] for a in cl.ANGLES),
    *(cl.SIN[a] for a in cl.ANGLES),
)


@cache
def kernel() -> Kernel:
    """The ``collinearity`` kernel (projection, scale factor, design matrix), reduced."""
    invariance, chain = cl.reduction_check()
    if not (is_zero(invariance) and is_zero(chain)):
        raise RuntimeError("the collinearity equations do not reduce to X - X0")
    outputs = [(n, cl.to_trig_symbols(cl.reduced(e))) for n, e in cl.kernel_outputs()]
    return Kernel(
        "collinearity",
        "Computed image coordinates, scale factor and design matrix of the collinearity equations",
        "eq. 1 with R = R_X(omega) R_Y(phi) R_Z(kappa) solved for x, y "
        "(derivations.classical.collinearity_equations) and its Jacobian "
        "(derivations.classical.design_matrix), in the reduced coordinates dX = X - X0, "
        "dY = Y - Y0, dZ = Z - Z0 (derivations.classical.reduced)",
        INPUTS,
        tuple(outputs),
    )


@cache
def rotation_kernel() -> Kernel:
    """The ``opk_rotation`` kernel: R = R_X(omega) R_Y(phi) R_Z(kappa), row-major, from the
    angles' cosines and sines."""
    r = cl.opk_rotation()
    outputs = [
        (f"r{i + 1}{j + 1}", cl.to_trig_symbols(r[i, j])) for i in range(3) for j in range(3)
    ]
    return Kernel(
        "opk_rotation",
        "Rotation matrix R_X(omega) R_Y(phi) R_Z(kappa), row-major",
        "derivations.classical.opk_rotation (image -> object as in eq. 1)",
        INPUTS[4:],
        tuple(outputs),
    )


def c_source() -> str:
    """The text of ``resection_collinearity.h``: both kernels as static C99 functions."""
    sources = (
        "Source: eq. 1 of Zavoti's paper with R = R_X(omega) R_Y(phi) R_Z(kappa)",
        "(image -> object); derivations.classical.",
    )
    lines = ["/*", *banner(GENERATOR, sources, " * "), " */"]
    lines += ["#ifndef RESECTION_COLLINEARITY_H", "#define RESECTION_COLLINEARITY_H"]
    for k in (kernel(), rotation_kernel()):
        lines += ["", *c_kernel(k)]
    return "\n".join(lines) + "\n\n#endif\n"


def numpy_source() -> str:
    """The generated module's text (ruff-formatted, byte-identical on every run)."""
    k = kernel()
    function = numpy_function(k, NumpyPrinter())
    sources = (
        "Source: eq. 1 of Zavoti's paper with R = R_X(omega) R_Y(phi) R_Z(kappa)",
        "(image -> object); derivations.classical.",
    )
    out = ['"""Collinearity equations in omega-phi-kappa and their design matrix.', ""]
    out += banner(GENERATOR, sources)
    out.append("")
    out.append("Inputs broadcast together (reduced object points X - X0 as arrays over points,")
    out.append("the rotation as scalars); every output has the broadcast shape. Op counts are")
    out.append("sympy.count_ops after CSE.")
    out.append('"""')
    out.append("")
    if any("np." in line for line in function):  # the printer uses np.sqrt for half powers
        out += ["import numpy as np", ""]
    out.append(f"__all__ = {[k.name]!r}")
    out.append("")
    out.append("")
    out += function
    return ruff_format("\n".join(out).rstrip() + "\n", TARGET)


def outputs() -> dict[Path, str]:
    """Every file this generator writes and its content."""
    return {TARGET: numpy_source(), TARGET_C: c_source()}
