"""Compiled backends only (metadata lives in pyproject.toml): ``resection._p3p_c`` and
``resection._refine_c``.

``resection._p3p_c`` is the hand-written loop ``src/resection/_p3p_ext.c`` around the
generated C99 solver ``src/resection/_generated/c/resection_p3p.c`` (compiled as a source,
never copied); ``resection._refine_c`` is the hand-written Gauss–Newton driver
``src/resection/_refine_ext.c`` around the generated header
``src/resection/_generated/c/resection_collinearity.h``. ``optional=True``: without a C
compiler the install still succeeds and ``resection.compiled.available()`` (and
``resection.compiled_refine.available()``) say why the numpy path is used. The SHA-256 of the
generated source is compiled in (``SOURCE_DIGEST``) so that a build older than the source
is refused at import (see ``resection.compiled`` and ``resection.compiled_refine``).

Paths and flags come from the generated ``src/resection/_generated/build.py`` (run by path:
no numpy needed here), the one place they are defined; see the reasons given there.
``-std=c99`` is the language the export is tested in (tests/test_c_export.py) and ``-O3`` is
about 7 % faster than ``-O2`` here and bit-identical to it (tests/test_compiled.py compares the
extension with the ``-O2`` export bit for bit).
"""

import hashlib
import runpy
from pathlib import Path

from setuptools import Extension, setup
from setuptools.command.build_ext import build_ext

PACKAGE = "src/resection/_generated"
BUILD = runpy.run_path(str(Path(__file__).parent / PACKAGE / "build.py"))
GENERATED = f"{PACKAGE}/{BUILD['SOURCE']}"
DIGEST = hashlib.sha256((Path(__file__).parent / GENERATED).read_bytes()).hexdigest()
REFINE = Path(__file__).parent / PACKAGE / BUILD["REFINE_HEADER"]
REFINE_DIGEST = hashlib.sha256(REFINE.read_bytes()).hexdigest()


class BuildExt(build_ext):
    """Compiler-specific flags (MSVC has no -std=c99; its C mode accepts the export)."""

    def build_extensions(self) -> None:
        msvc = self.compiler.compiler_type == "msvc"
        for ext in self.extensions:
            # (after CPython's CFLAGS on the command line, so these win)
            flags = BUILD["MSVC_CFLAGS"] if msvc else BUILD["EXTENSION_CFLAGS"]
            ext.extra_compile_args = list(flags)
            ext.libraries = [] if msvc else list(BUILD["LIBRARIES"])
        super().build_extensions()


setup(
    ext_modules=[
        Extension(
            "resection._p3p_c",
            # (_p3p_avx2.c: the generated source again, for AVX2 + FMA where GCC builds it)
            sources=["src/resection/_p3p_ext.c", GENERATED, "src/resection/_p3p_avx2.c"],
            include_dirs=[f"{PACKAGE}/{BUILD['C_DIR']}"],
            # unquoted: 64 hex digits are one preprocessing token, stringified in C
            # (no shell/command-line quoting of '"' on any platform)
            define_macros=[("RESECTION_P3P_SOURCE_DIGEST", DIGEST)],
            optional=True,
        ),
        # the refinement of resect: hand-written driver, generated kernels (a header)
        Extension(
            "resection._refine_c",
            sources=["src/resection/_refine_ext.c"],
            include_dirs=[f"{PACKAGE}/{BUILD['C_DIR']}"],
            define_macros=[("RESECTION_REFINE_SOURCE_DIGEST", REFINE_DIGEST)],
            optional=True,
        ),
    ],
    cmdclass={"build_ext": BuildExt},
)
