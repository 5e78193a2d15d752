"""The compiled timing loops: the C export in a C loop, PoseLib's ``poselib::p3p`` in a C++ loop.

Both harnesses are files of this package (``harness/p3p_loop.c``, ``harness/poselib_loop.cc``),
compiled on the fly with :data:`BUILD_FLAGS` by the system compilers (``$CC`` / ``$CXX``).
"""

from __future__ import annotations

import ctypes
import functools
import os
import shutil
import subprocess
import tempfile
from importlib import resources
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from resection import c_export
from resection._generated import build

Array = NDArray[np.float64]

#: Every compiler flag the benchmark uses, recorded in its JSON output. C: ISO C99 (the
#: language the export is tested in; it also keeps GCC from contracting multiply-adds) at the
#: optimisation level of the compiled backend (setup.py) and of CMake's Release builds, as of
#: PoseLib's wheel. C++: the PoseLib loop only calls into the wheel, whose own flags apply.
BUILD_FLAGS: dict[str, tuple[str, ...]] = {
    "c": build.EXTENSION_CFLAGS,
    "c++": ("-std=c++17", "-O2", "-fPIC", "-shared"),
}

#: ``int poselib::p3p(const std::vector<Eigen::Vector3d>& x, const std::vector<Eigen::Vector3d>& X,
#: std::vector<poselib::CameraPose>* output)``, exported by the poselib wheel's ``_core`` module.
POSELIB_P3P_SYMBOL = (
    "_ZN7poselib3p3pERKSt6vectorIN5Eigen6MatrixIdLi3ELi1ELi0ELi3ELi1EEESaIS3_EES7_"
    "PS0_INS_10CameraPoseESaIS8_EE"
)


class SolverUnavailable(RuntimeError):
    """A solver that cannot run here (no compiler, symbol missing); its row is left out."""


def harness_source(name: str) -> str:
    """The text of the harness file ``name`` (``p3p_loop.c`` or ``poselib_loop.cc``)."""
    return (resources.files(__package__) / "harness" / name).read_text(encoding="utf-8")


def cxx_compiler() -> str | None:
    """The system C++ compiler (``$CXX`` or ``c++``), or ``None`` if there is none."""
    return shutil.which(os.environ.get("CXX", "c++"))


def compiler_version(path: str | None) -> str | None:
    """First line of ``path --version`` (for the benchmark's record), ``None`` without one."""
    if path is None:
        return None
    res = subprocess.run([path, "--version"], capture_output=True, text=True, check=False)
    return res.stdout.splitlines()[0] if res.returncode == 0 and res.stdout else None


def c_loop(
    image: Array,
    objects: Array,
    camera_constant: Array,
    reps: int = 3,
    *,
    batch: bool = False,
    extra_flags: tuple[str, ...] = (),
) -> tuple[NDArray[np.int32], Array, Array, float]:
    """``resection_p3p`` on N problems in a C loop (``batch``: one ``resection_p3p_batch``
    call), compiled with :data:`BUILD_FLAGS` and ``extra_flags`` (e.g. ``-mavx2 -mfma``):
    (count (N,), rotation (N, 4, 3, 3), centre (N, 4, 3), best time of ``reps`` passes in
    seconds). :class:`SolverUnavailable` where the flags do not compile or the program they
    give does not run on this CPU."""
    cc = c_export.compiler()
    if cc is None:
        raise SolverUnavailable("no C compiler (set CC or install cc)")
    n = image.shape[0]
    with tempfile.TemporaryDirectory() as tmp:
        d = Path(tmp)
        (d / "p3p_loop.c").write_text(harness_source("p3p_loop.c"), encoding="utf-8")
        exe = d / "p3p_loop"
        cmd = [cc, *BUILD_FLAGS["c"], *extra_flags, f"-I{c_export.SOURCE_DIR}"]
        cmd.append(str(d / "p3p_loop.c"))
        res = subprocess.run(
            [*cmd, str(c_export.SOURCE), "-o", str(exe), "-lm"],
            capture_output=True,
            text=True,
            check=False,
        )
        if res.returncode != 0:
            raise SolverUnavailable(f"compiling the C harness failed:\n{res.stderr}")
        data = np.concatenate(
            [image.reshape(n, 6), objects.reshape(n, 9), camera_constant[:, None]], axis=1
        )
        with open(d / "in.bin", "wb") as f:
            f.write(ctypes.c_long(n))
            f.write(np.ascontiguousarray(data, dtype=np.float64).tobytes())
        args = [str(exe), str(d / "in.bin"), str(d / "out.bin"), str(reps)]
        res = subprocess.run([*args, "batch"] if batch else args, check=False)
        if res.returncode != 0:  # e.g. SIGILL: the CPU lacks an instruction set of the flags
            raise SolverUnavailable(f"the C harness built with {extra_flags} failed to run")
        raw = (d / "out.bin").read_bytes()
    best = float(np.frombuffer(raw[:8], dtype=np.float64)[0])
    count = np.frombuffer(raw[8 : 8 + 4 * n], dtype=np.int32).copy()
    rest = np.frombuffer(raw[8 + 4 * n :], dtype=np.float64)
    rotation = rest[: 36 * n].reshape(n, 4, 3, 3).copy()
    centre = rest[36 * n :].reshape(n, 4, 3).copy()
    return count, rotation, centre, best


_CPP_ERRORS = {
    -1: "poselib._core is not loaded in this process",
    -2: f"poselib._core does not export {POSELIB_P3P_SYMBOL}",
    -3: "poselib::CameraPose layout differs from the stand-in (alignas(32) {Vector4d q, t})",
    -4: "out of memory",
    -5: "poselib::p3p returned more than four solutions",
}


@functools.cache
def _poselib_cpp_loop() -> ctypes._CFuncPtr:
    """Compile ``harness/poselib_loop.cc`` into a shared library and load it into this process."""
    cxx = cxx_compiler()
    if cxx is None:
        raise SolverUnavailable("no C++ compiler (set CXX or install c++)")
    with tempfile.TemporaryDirectory() as tmp:
        src, lib = Path(tmp) / "poselib_loop.cc", Path(tmp) / "poselib_loop.so"
        src.write_text(harness_source("poselib_loop.cc"), encoding="utf-8")
        cmd = [cxx, *BUILD_FLAGS["c++"], f'-DSYMBOL="{POSELIB_P3P_SYMBOL}"']
        res = subprocess.run(
            [*cmd, str(src), "-o", str(lib), "-ldl"], capture_output=True, text=True, check=False
        )
        if res.returncode != 0:
            raise SolverUnavailable(f"compiling the PoseLib C++ harness failed:\n{res.stderr}")
        fn = ctypes.CDLL(str(lib)).poselib_p3p_loop  # stays mapped after the file is deleted
    ptr = ctypes.c_void_p
    fn.argtypes = [ctypes.c_char_p, ctypes.c_long, ptr, ptr, ctypes.c_int, ptr, ptr, ptr, ptr]
    fn.restype = ctypes.c_int
    return fn


def poselib_p3p_cpp(x: Array, objects: Array, reps: int = 3) -> tuple[NDArray, Array, Array, float]:
    """PoseLib's compiled ``poselib::p3p`` on N problems, called from a C++ loop.

    ``x`` (N, 3, 3) unit bearing vectors (PoseLib requires them normalised), ``objects``
    (N, 3, 3). Returns (count (N,), q (N, 4, 4) as (w, x, y, z), t (N, 4, 3), best time of
    ``reps`` passes in seconds). The solver is looked up in the poselib extension already
    loaded by ``import poselib`` (dlopen with RTLD_NOLOAD + dlsym of the mangled name), so it
    runs with the wheel's own build flags. Raises :class:`SolverUnavailable` if it cannot.
    """
    try:
        import poselib
    except ImportError as e:
        raise SolverUnavailable(f"poselib not importable: {e}") from e
    fn = _poselib_cpp_loop()
    x = np.ascontiguousarray(x, dtype=np.float64)
    objects = np.ascontiguousarray(objects, dtype=np.float64)
    n = x.shape[0]
    if x.shape != (n, 3, 3) or objects.shape != (n, 3, 3):
        raise ValueError(f"x and objects must be (N, 3, 3), got {x.shape} and {objects.shape}")
    count = np.zeros(n, dtype=np.int32)
    q = np.zeros((n, 4, 4))
    t = np.zeros((n, 4, 3))
    seconds = np.zeros(1)
    status = fn(
        poselib._core.__file__.encode(),
        n,
        x.ctypes.data,
        objects.ctypes.data,
        reps,
        count.ctypes.data,
        q.ctypes.data,
        t.ctypes.data,
        seconds.ctypes.data,
    )
    if status != 0:
        raise SolverUnavailable(_CPP_ERRORS.get(status, f"harness status {status}"))
    return count, q, t, float(seconds[0])
