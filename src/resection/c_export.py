"""Build and call the generated C99 solver (``_generated/c/resection_p3p.{h,c}``) via ctypes.

For tests and benchmarks: :func:`build` compiles the generated source with the system C
compiler into a shared library, :func:`load` wraps ``resection_p3p`` for numpy arrays.
"""

from __future__ import annotations

import ctypes
import os
import shutil
import subprocess
from collections.abc import Callable
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike

from resection._generated import build as _build

_GENERATED = Path(__file__).resolve().parent / "_generated"
#: The generated C export (paths and flags from ``_generated/build.py``).
SOURCE_DIR = _GENERATED / _build.C_DIR
SOURCE = _GENERATED / _build.SOURCE
HEADER = _GENERATED / _build.HEADER
#: The flags the C export is required to compile cleanly with.
CFLAGS = _build.STRICT_CFLAGS


def compiler() -> str | None:
    """The system C compiler (``$CC`` or ``cc``), or ``None`` if there is none."""
    return shutil.which(os.environ.get("CC", "cc"))


def build(directory: Path, *, extra: tuple[str, ...] = ()) -> Path:
    """Compile the generated source into ``directory/libresection_p3p.so``; return its path.

    Raises ``RuntimeError`` with the compiler's output on failure or on any warning.
    """
    cc = compiler()
    if cc is None:
        raise RuntimeError("no C compiler found (set CC or install cc)")
    out = Path(directory) / "libresection_p3p.so"
    libs = [f"-l{lib}" for lib in _build.LIBRARIES]
    cmd = [cc, *CFLAGS, "-fPIC", "-shared", *extra, str(SOURCE), "-o", str(out), *libs]
    res = subprocess.run(cmd, capture_output=True, text=True, check=False)
    if res.returncode != 0 or res.stderr.strip():
        raise RuntimeError(f"{' '.join(cmd)} failed or warned:\n{res.stderr}")
    return out


def load(library: Path) -> Callable[[ArrayLike, ArrayLike, float], tuple[np.ndarray, np.ndarray]]:
    """``solve(image (3,2), object (3,3), z) -> (rotation (n,3,3), centre (n,3))`` from the C
    library built by :func:`build` (n = number of solutions returned by C)."""
    lib = ctypes.CDLL(str(library))
    fn = lib.resection_p3p
    dptr = ctypes.POINTER(ctypes.c_double)
    fn.argtypes = [dptr, dptr, ctypes.c_double, dptr, dptr]
    fn.restype = ctypes.c_int

    def solve(image: ArrayLike, objects: ArrayLike, z: float) -> tuple[np.ndarray, np.ndarray]:
        im = np.ascontiguousarray(image, dtype=float).reshape(3, 2)
        ob = np.ascontiguousarray(objects, dtype=float).reshape(3, 3)
        rot = np.zeros((4, 3, 3))
        cen = np.zeros((4, 3))
        n = fn(
            im.ctypes.data_as(dptr),
            ob.ctypes.data_as(dptr),
            float(z),
            rot.ctypes.data_as(dptr),
            cen.ctypes.data_as(dptr),
        )
        return rot[:n].copy(), cen[:n].copy()

    return solve
