"""Paths and compiler flags of the C export, emitted as ``_generated/build.py``: the one
place setup.py (which reads it without importing numpy), ``resection.c_export``,
``resection.compiled`` and the benchmarks take them from."""

from __future__ import annotations

from derivations.codegen.banner import banner
from derivations.codegen.names import GENERATED
from derivations.codegen.printers import ruff_format

#: name: (value, why)
SETTINGS: dict[str, tuple[object, str]] = {
    "C_DIR": ("c", "Directory of the C export, relative to this package."),
    "SOURCE": ("c/resection_p3p.c", "The C99 solver (driver and kernels), relative."),
    "HEADER": ("c/resection_p3p.h", "Its public header, relative."),
    "REFINE_HEADER": (
        "c/resection_collinearity.h",
        "The collinearity kernels in C99 (the compiled refinement of resect), relative.",
    ),
    "STRICT_CFLAGS": (
        ("-std=c99", "-O2", "-Wall", "-Wextra", "-pedantic"),
        "Flags the export must compile with cleanly (no warning; tested with -Werror too).",
    ),
    "EXTENSION_CFLAGS": (
        ("-std=c99", "-O3", "-fno-math-errno", "-fno-trapping-math"),
        "Flags of the CPython extension: ISO C99 (also keeps GCC from contracting a*b+c into "
        "FMAs, so results round like numpy) at -O3 (bit-identical to -O2, tested); sqrt "
        "without errno (the solver reads none) is one instruction, and without traps (the "
        "solver enables none) a select of a division or a product may be evaluated on both "
        "sides: both let the batch's loops over lanes vectorise, with the same IEEE results; "
        "never "
        "-ffast-math (it breaks the isfinite checks) nor -march=native (wheels).",
    ),
    "MSVC_CFLAGS": (("/O2",), "The same for MSVC (no -std=c99; its C mode accepts the export)."),
    "LIBRARIES": (("m",), "sqrt, cbrt, ...: libm where it is separate (not with MSVC)."),
}


def build_source() -> str:
    """The text of ``_generated/build.py`` (literals only: setup.py runs it by path)."""
    out = ['"""Paths and compiler flags of the generated C export.', ""]
    out += banner("derivations.codegen.build", ("No imports: setup.py runs this file by path.",))
    out += ['"""', ""]
    for name, (value, why) in SETTINGS.items():
        out += [f"#: {why}", f"{name} = {value!r}"]
    return ruff_format("\n".join(out) + "\n", GENERATED / "build.py")
