"""The C99 backend: the public header, and the source = the hand-written driver
(``c/resection_p3p_driver.c``) with the generated kernels, constants and layouts in place of
its ``#include "resection_p3p_kernels.h"``.

Every kernel is a ``static void name(const double in[], double out[])``; its layout is
emitted as ``RP3P_<NAME>_IN_<input>`` / ``_OUT_<output>`` offsets, ``_IN_SIZE`` /
``_OUT_SIZE``, and ``_IN_<BLOCK>`` / ``_OUT_<BLOCK>`` for each of :data:`BLOCKS` that occurs
contiguously and in order, so the driver has no magic offsets. The kernels of the batch's
common path (:data:`LANE_KERNELS`) are emitted also as ``name_lanes(in, out, n)`` over
``n`` <= ``RP3P_LANES`` problems in structure-of-arrays form: the same expressions in a loop
the compiler vectorises.
"""

from __future__ import annotations

import textwrap
from pathlib import Path

from derivations import alignment
from derivations import symbols as s
from derivations.codegen import constants, scale_stages
from derivations.codegen.banner import P3P_SOURCES, banner
from derivations.codegen.catalogue import c_kernels
from derivations.codegen.kernel import Kernel
from derivations.codegen.names import GRAM_INPUTS, LAMBDAS, ROOT, SIDE_INPUTS, clean, data_inputs
from derivations.codegen.printers import CPrinter

TEMPLATES = Path(__file__).resolve().parent / "c"
DRIVER = TEMPLATES / "resection_p3p_driver.c"
API = TEMPLATES / "resection_p3p_api.h"
KERNELS_INCLUDE = '#include "resection_p3p_kernels.h"'
GENERATOR = "derivations.codegen.c_backend"


def _names(symbols) -> tuple[str, ...]:
    return tuple(clean(v) for v in symbols)


#: Named runs of inputs/outputs that the driver copies as a whole.
BLOCKS: dict[str, tuple[str, ...]] = {
    "GD": _names(GRAM_INPUTS),
    "LAM": _names(LAMBDAS),
    "IMAGE": _names(data_inputs()[:7]),
    "DIFFS": _names(data_inputs()[7:]),
    "SIDE": _names(SIDE_INPUTS[7:13]),
    "DIST": _names(SIDE_INPUTS[13:16]),
    "ROT": _names(alignment.ROT),
    "DUAL": _names(v for row in alignment.DUAL for v in row),
    "MEAN": _names(alignment.MEAN),
    "POINTS": _names(v for i in (1, 2, 3) for v in (s.X[i], s.Y[i], s.Z[i])),
}


def _offsets(prefix: str, names: list[str]) -> list[str]:
    """``#define``s of one side of a kernel: size, each name, each block found in it."""
    if len(set(names)) != len(names) or set(names) & set(BLOCKS):
        raise RuntimeError(f"{prefix}: names must be unique and differ from the block names")
    out = [f"#define {prefix}_SIZE {len(names)}"]
    out += [f"#define {prefix}_{n} {i}" for i, n in enumerate(names)]
    for block, members in BLOCKS.items():
        for i in range(len(names) - len(members) + 1):
            if tuple(names[i : i + len(members)]) == members:
                out.append(f"#define {prefix}_{block} {i}")
                break
    return out


def layout(k: Kernel) -> list[str]:
    """The named offsets of a kernel's input and output arrays."""
    prefix = f"RP3P_{k.name.upper()}"
    return [*_offsets(prefix + "_IN", k.input_names), *_offsets(prefix + "_OUT", k.output_names)]


def c_kernel(k: Kernel) -> list[str]:
    """One kernel as a static C function (inputs unpacked, temporaries, outputs)."""
    p = CPrinter()
    reps, reduced = k.cse()
    size = f"RP3P_{k.name.upper()}"
    lines = [
        f"/* {k.summary}. From {k.equations}; {k.op_count} ops after CSE.",
        f" * in:  {', '.join(k.input_names)}",
        f" * out: {', '.join(k.output_names)} */",
        *layout(k),
        f"static void {k.name}(const double in[{size}_IN_SIZE], double out[{size}_OUT_SIZE])",
        "{",
    ]
    used = set().union(*(e.free_symbols for _, e in reps), *(e.free_symbols for e in reduced))
    used_names = {v.name for v in used}
    for idx, name in enumerate(k.input_names):
        if name in used_names:  # unused inputs are not unpacked (no -Wunused warnings)
            lines.append(f"    const double {name} = in[{idx}];")
    for sym, e in reps:
        lines.append(f"    const double {sym} = {p.doprint(e)};")
    for idx, e in enumerate(reduced):
        lines.append(f"    out[{idx}] = {p.doprint(e)};")
    lines.append("}")
    return lines


#: Candidates solved side by side by ``resection_p3p_batch`` (a block of problems, up to
#: four candidates each): the row length of the lane kernels' structure-of-arrays buffers.
LANES = 32

#: The kernels of the batch's common path, emitted also as ``<name>_lanes``.
LANE_KERNELS = (
    "scale_system",
    "object_dual_basis",
    "eliminant",
    "back_substitution",
    "side_newton_step",
    "side_residual",
    "side_jacobian",
    "alignment",
    "orthonormalisation",
    "mean_centre",
)


def c_lane_kernel(k: Kernel) -> list[str]:
    """A kernel over ``n`` <= RP3P_LANES lanes in structure-of-arrays form (value i of lane l
    at ``[i * RP3P_LANES + l]``): the expressions of :func:`c_kernel` in a loop over the lanes
    that the compiler can vectorise (no branches, unit stride, ``restrict`` buffers)."""
    p = CPrinter()
    reps, reduced = k.cse()
    lines = [
        f"/* {k.name} on lanes 0 .. n-1 (structure of arrays, see RP3P_LANES) */",
        f"static void {k.name}_lanes(const double *restrict in, double *restrict out, int n)",
        "{",
        "    int l;",
        "    for (l = 0; l < n; ++l) {",
    ]
    used = set().union(*(e.free_symbols for _, e in reps), *(e.free_symbols for e in reduced))
    used_names = {v.name for v in used}
    for idx, name in enumerate(k.input_names):
        if name in used_names:
            lines.append(f"        const double {name} = in[{idx} * RP3P_LANES + l];")
    for sym, e in reps:
        lines.append(f"        const double {sym} = {p.doprint(e)};")
    for idx, e in enumerate(reduced):
        lines.append(f"        out[{idx} * RP3P_LANES + l] = {p.doprint(e)};")
    lines += ["    }", "}"]
    return lines


def c_constants() -> list[str]:
    """The shared solver constants and the fallback index as ``RP3P_`` ``#define``s."""
    out = []
    for c in constants.SOLVER:
        out += textwrap.wrap(c.doc, 92, initial_indent="/* ", subsequent_indent=" * ")
        out[-1] += " */"
        out.append(f"#define RP3P_{c.name} {c.literal}")
    out.append("/* 0-based index of the scale factor with the fallback of fallback_scale */")
    out.append(f"#define RP3P_FALLBACK_INDEX {scale_stages.fallback_index()}")
    out.append("/* lanes of the batch: candidates side by side (row length of its buffers) */")
    out.append(f"#define RP3P_LANES {LANES}")
    return out


def c_kernels_text() -> str:
    """The generated part of the C source: constants, then each kernel with its layout."""
    lines = ["/* ---- generated: constants (derivations.codegen.constants) ---- */", *c_constants()]
    lines.append("")
    lines.append("/* ---- generated: kernels (derivations.codegen.catalogue) ---- */")
    for k in c_kernels():
        lines += ["", *c_kernel(k)]
        if k.name in LANE_KERNELS:
            lines += ["", *c_lane_kernel(k)]
    return "\n".join(lines) + "\n"


def c_kernels_header() -> str:
    """:func:`c_kernels_text` as ``resection_p3p_kernels.h``, which the driver includes when
    it is compiled on its own (the export has the text in place of the include)."""
    lines = ["/*", *banner(GENERATOR, P3P_SOURCES, " * "), " */"]
    lines += ["#ifndef RESECTION_P3P_KERNELS_H", "#define RESECTION_P3P_KERNELS_H", ""]
    return "\n".join(lines) + "\n" + c_kernels_text() + "\n#endif\n"


def c_header() -> str:
    """``resection_p3p.h``: the API (template ``c/resection_p3p_api.h``) and the kernel list."""
    lines = ["/*", *banner(f"{GENERATOR}, template {_rel(API)}", P3P_SOURCES, " * "), " *"]
    lines.append(" * Kernels (static in resection_p3p.c), sympy.count_ops after CSE:")
    for k in c_kernels():
        lines.append(f" *   {k.name:<20s} {k.op_count:5d} ops   {k.equations}")
    lines += [" */", "#ifndef RESECTION_P3P_H", "#define RESECTION_P3P_H", ""]
    lines += ["#ifdef __cplusplus", 'extern "C" {', "#endif", ""]
    lines.append(API.read_text(encoding="utf-8").rstrip())
    lines += ["", "#ifdef __cplusplus", "}", "#endif", "", "#endif /* RESECTION_P3P_H */"]
    return "\n".join(lines) + "\n"


def c_source() -> str:
    """``resection_p3p.c``: the driver template with the generated kernels included."""
    driver = DRIVER.read_text(encoding="utf-8")
    if driver.count(KERNELS_INCLUDE) != 1:
        raise RuntimeError(f"{DRIVER.name}: expected one line {KERNELS_INCLUDE}")
    head = ["/*", *banner(f"{GENERATOR}, template {_rel(DRIVER)}", P3P_SOURCES, " * "), " */"]
    return "\n".join(head) + "\n" + driver.replace(KERNELS_INCLUDE, c_kernels_text().rstrip())


def _rel(path: Path) -> str:
    return path.relative_to(ROOT).as_posix()
