"""The floating-point path of this process: BLAS kernel, numpy's SIMD dispatch, libm variant.

    python .ci/cpu_path.py --json > default.json             # record the machine's own path
    ALTERNATIVE... python .ci/cpu_path.py --differs default.json   # exit 1 unless all differ

CI re-runs the notebooks on another path (.ci/run: OPENBLAS_CORETYPE, NPY_DISABLE_CPU_FEATURES,
GLIBC_TUNABLES); this check proves the variables took effect: each of the three parts then
rounds some results differently from the machine's own path (a fingerprint: a hash of results
that the part computes).
"""

from __future__ import annotations

import argparse
import hashlib
import json
import math
import sys
from pathlib import Path

import numpy as np


def _digest(values: np.ndarray) -> str:
    return hashlib.sha256(np.ascontiguousarray(values, dtype=np.float64).tobytes()).hexdigest()[:16]


def path() -> dict[str, object]:
    """Names and fingerprints of the three parts on this process's path."""
    from numpy._core._multiarray_umath import __cpu_dispatch__ as dispatch
    from numpy._core._multiarray_umath import __cpu_features__ as features
    from threadpoolctl import threadpool_info

    x = np.random.default_rng(0).uniform(-10.0, 10.0, 20_000)
    a = x[:2500].reshape(50, 50)
    return {
        "blas": [(i["internal_api"], i.get("architecture")) for i in threadpool_info()],
        "numpy_simd": [f for f in dispatch if features.get(f)],
        "blas_fingerprint": _digest(np.concatenate([(a @ a).ravel(), np.linalg.solve(a, x[:50])])),
        "numpy_simd_fingerprint": _digest(np.concatenate([np.exp(x / 3), np.log(np.abs(x))])),
        "libm_fingerprint": _digest(np.array([math.sin(v) + math.atan2(v, 1.3) for v in x])),
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python .ci/cpu_path.py", description=__doc__)
    parser.add_argument("--json", action="store_true", help="print the path as JSON")
    parser.add_argument("--differs", type=Path, help="a recorded path this one must differ from")
    args = parser.parse_args(argv)
    here = path()
    if args.json:
        print(json.dumps(here))
        return 0
    print(f"BLAS {here['blas']}, numpy SIMD {here['numpy_simd']}")
    if args.differs is None:
        return 0
    other = json.loads(args.differs.read_text(encoding="utf-8"))
    same = [k for k in here if k.endswith("_fingerprint") and here[k] == other[k]]
    for k in same:
        print(f"{k}: the same results as the recorded path: the variables took no effect")
    return 1 if same else 0


if __name__ == "__main__":
    sys.exit(main())
