"""Benchmark of P3P solvers: ``python -m resection.bench`` (see :mod:`resection.bench.cli`).

One job per module: :mod:`~resection.bench.problems` (random problems with ground truth, also
used by the tests), :mod:`~resection.bench.scoring` (accuracy against the ground truth),
:mod:`~resection.bench.native` (the C and C++ timing loops, ``harness/``),
:mod:`~resection.bench.adapters` (one adapter per solver), :mod:`~resection.bench.runner`
(every solver on the same problems), :mod:`~resection.bench.report` (the JSON record) and
:mod:`~resection.bench.page` (the record rendered as ``notebooks/benchmarks.md``).
"""

from resection.bench.adapters import (
    solve_batch,
    solve_c,
    solve_opencv,
    solve_poselib,
    solve_poselib_cpp,
    solve_resection,
)
from resection.bench.native import (
    BUILD_FLAGS,
    POSELIB_P3P_SYMBOL,
    SolverUnavailable,
    poselib_p3p_cpp,
)
from resection.bench.problems import (
    PROTOCOLS,
    Problems,
    aerial_protocol,
    half_turn_problem,
    poselib_protocol,
)
from resection.bench.report import table
from resection.bench.runner import C_EXPORT, POSELIB_CPP, POSELIB_LOOP, SINGLE, SOLVERS, run
from resection.bench.scoring import (
    Accuracy,
    Solutions,
    centre_error,
    matched_errors,
    matches,
    ray_errors,
    rotation_error,
    score,
)

__all__ = [
    "BUILD_FLAGS",
    "C_EXPORT",
    "POSELIB_CPP",
    "POSELIB_LOOP",
    "POSELIB_P3P_SYMBOL",
    "PROTOCOLS",
    "SINGLE",
    "SOLVERS",
    "Accuracy",
    "Problems",
    "Solutions",
    "SolverUnavailable",
    "aerial_protocol",
    "centre_error",
    "half_turn_problem",
    "matched_errors",
    "matches",
    "poselib_p3p_cpp",
    "poselib_protocol",
    "ray_errors",
    "rotation_error",
    "run",
    "score",
    "solve_batch",
    "solve_c",
    "solve_opencv",
    "solve_poselib",
    "solve_poselib_cpp",
    "solve_resection",
    "table",
]
