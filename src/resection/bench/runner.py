"""Time and score every solver on the same problems, in one run (:func:`run`)."""

from __future__ import annotations

import functools
from collections.abc import Mapping

import numpy as np

from resection.bench import adapters
from resection.bench.adapters import Adapter, SolverUnavailable
from resection.bench.problems import PROTOCOLS
from resection.bench.scoring import Accuracy

POSELIB_LOOP = "poselib.p3p (Python loop)"
POSELIB_CPP = "poselib::p3p (C++ loop)"
C_EXPORT = "C export (C loop)"

#: the solvers called once per problem, timed on the first ``single`` problems only
SINGLE = ("resection.p3p (compiled)", "resection.p3p (numpy)")

#: the C export's loops also built for wider vectors than the portable baseline (on top of
#: the build flags): row name suffix -> extra compiler flags
VECTOR_FLAGS: dict[str, tuple[str, ...]] = {
    "+ -mavx2 -mfma": ("-mavx2", "-mfma"),
    "+ -march=native": ("-march=native",),
}

SOLVERS: dict[str, Adapter] = {
    SINGLE[0]: adapters.solve_resection,
    SINGLE[1]: functools.partial(adapters.solve_resection, backend="numpy"),
    "resection.p3p_batch (compiled)": adapters.solve_batch,
    "resection.p3p_batch (numpy)": functools.partial(adapters.solve_batch, backend="numpy"),
    C_EXPORT: adapters.solve_c,
    "C export batch (C loop)": functools.partial(adapters.solve_c, batch=True),
    **{
        f"C export{kind} (C loop {suffix})": functools.partial(
            adapters.solve_c, batch=bool(kind), extra_flags=flags
        )
        for suffix, flags in VECTOR_FLAGS.items()
        for kind in ("", " batch")
    },
    POSELIB_CPP: adapters.solve_poselib_cpp,
    POSELIB_LOOP: adapters.solve_poselib,
    "cv2.solveP3P (Python loop)": adapters.solve_opencv,
}


def run(
    n: int,
    protocol: str,
    seed: int,
    *,
    chunk: int = 100_000,
    single: int = 2_000,
    solvers: Mapping[str, Adapter] = SOLVERS,
) -> list[dict]:
    """Time and score ``solvers`` on ``n`` problems of ``protocol`` (generated and solved in
    chunks, every solver on the same chunk).

    The solvers named in :data:`SINGLE` (one Python call per problem) are timed and scored on
    the first ``single`` problems only (their per-call overhead makes 10⁶ calls impractical).
    Each row is ``{"solver", "n", "ns" (time per problem), **Accuracy.summary()}``; a solver
    that raises :class:`SolverUnavailable` gets ``{"solver", "unavailable": reason}``.
    """
    if protocol not in PROTOCOLS:
        raise ValueError(f"protocol must be one of {sorted(PROTOCOLS)}, got {protocol!r}")
    if n < 1:
        raise ValueError(f"n must be at least 1, got {n}")
    rng = np.random.default_rng(seed)
    missing: dict[str, str] = {}
    acc = {name: Accuracy() for name in solvers}
    secs = dict.fromkeys(solvers, 0.0)
    count = dict.fromkeys(solvers, 0)
    done = 0
    while done < n:
        m = min(chunk, n - done)
        prob = PROTOCOLS[protocol](m, rng)
        for name, fn in solvers.items():
            if name in missing:
                continue
            sub = prob
            if name in SINGLE:
                k = min(m, single - count[name])
                if k <= 0:
                    continue
                sub = prob[:k]
            try:
                sol, dt = fn(sub)
            except SolverUnavailable as e:
                missing[name] = str(e)
                continue
            acc[name].add(sol, sub)
            secs[name] += dt
            count[name] += len(sub)
        done += m
    return [
        {"solver": name, "unavailable": missing[name]}
        if name in missing
        else {
            "solver": name,
            "n": count[name],
            "ns": secs[name] / count[name] * 1e9,
            **acc[name].summary(),
        }
        for name in solvers
    ]
