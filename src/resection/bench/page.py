"""Render a benchmark record (:mod:`resection.bench.report`) as the page ``benchmarks.md``.

The prose says what is measured; every figure is read from the record, so the page cannot
drift from the run it reports. ``tests/test_bench_page.py`` re-renders the committed record.
"""

from __future__ import annotations

from typing import Any

from resection.bench.report import (
    PROTOCOL_TITLES,
    format_exp,
    format_found,
    format_ratio,
    format_time,
    format_tolerance,
    same_run_ratio,
)
from resection.bench.runner import C_EXPORT, POSELIB_CPP, POSELIB_LOOP, SINGLE
from resection.bench.scoring import CENTRE_TOLERANCE, RAY_TOLERANCE, ROTATION_TOLERANCE

RENDER_COMMAND = (
    "python -m resection.bench --render notebooks/benchmarks.json --output notebooks/benchmarks.md"
)

INTRO = """\
# Benchmarks

Random P3P problems with known ground truth, solved by every solver on the same problems in
one run: `resection.p3p` (one call per problem) and `resection.p3p_batch` (one call for all),
each with the compiled backend (the extension built from the generated C) and the numpy
backend; the generated C export called from a C loop; PoseLib's compiled `poselib::p3p`
(Ding et al. 2023) called from a C++ loop through the symbol the poselib wheel exports; and
`poselib.p3p` and `cv2.solveP3P` in Python loops, whose time includes their binding overhead.

Times are per problem, from one run on the machine below; on a shared machine they drift
between runs, so compare the **ratios within one run**, not times across runs. Where other
work loads the machine (the load average below), the ratios move between runs too; a single
run of this size is a snapshot, not a rating. "Speed vs
`poselib.p3p`" is the time of PoseLib's Python loop divided by the row's (above 1: faster than
it), "time vs `poselib::p3p`" the row's time divided by that of PoseLib's compiled solver
(below 1: faster than it).

A problem's ground truth is *found* when a returned pose is within {rot} rad in rotation and
{cen} of the object distance in centre; *missed* counts the problems where it is not; a
returned pose is *spurious* when it is not the ground truth and does not reproduce the three
image rays within {ray} rad. Errors are the rotation errors (rad) of the matching poses.

The problem generators are `resection.bench.poselib_protocol` (PoseLib's own generator:
uniform rotation, t in [−1, 1]³, image points in a 70° field of view, depths 0.1–10) and
`resection.bench.aerial_protocol` (a near-nadir frame camera, camera constant 120 mm, over
flat terrain 800–1500 m below, tilts within ±3°, UTM-sized object coordinates).

To measure again and re-render this page:

```bash
{command}
{render}
```
"""


def _run_table(rec: dict[str, Any]) -> list[str]:
    m = rec["machine"]
    pk = m["packages"]
    flags = rec["build_flags"]
    rows = [
        ("command", f"`{rec['command']}`"),
        ("date (UTC)", rec["date"]),
        ("wall time of the run", f"{rec['wall_seconds']:.0f} s"),
        ("processor", f"{m['processor']} ({m['cpus']} logical CPUs), single-threaded runs"),
        ("load average (1, 5, 15 min)", ", ".join(f"{x:.2f}" for x in m["load_average"])),
        ("niceness of the run", str(m["niceness"])),
        ("system", f"{m['platform']}, Python {m['python']}"),
        ("packages", ", ".join(f"{k} {v}" for k, v in pk.items() if v is not None)),
        ("C compiler", f"{m['c_compiler']}: `{' '.join(flags['c'])}` (C export loop)"),
        ("C++ compiler", f"{m['cxx_compiler']}: `{' '.join(flags['c++'])}` (PoseLib loop)"),
        ("compiled backend", "built" if m["compiled_backend"] else "not built: numpy rows only"),
    ]
    return ["| run | |", "|---|---|", *(f"| {k} | {v} |" for k, v in rows)]


def _time_table(rows: list[dict]) -> list[str]:
    ns = {r["solver"]: r["ns"] for r in rows if "ns" in r}
    loop, cpp = ns.get(POSELIB_LOOP), ns.get(POSELIB_CPP)
    out = [
        f"| solver | problems | time / problem | speed vs `{POSELIB_LOOP}` "
        f"| time vs `{POSELIB_CPP}` |",
        "|---|---:|---:|---:|---:|",
    ]
    for r in rows:
        if "unavailable" in r:
            out.append(f"| {r['solver']} | not run: {r['unavailable']} | | | |")
            continue
        out.append(
            f"| {r['solver']} | {r['n']} | {format_time(r['ns'])} | "
            f"{format_ratio(loop, r['ns'])} | {format_ratio(r['ns'], cpp)} |"
        )
    return out


def _accuracy_table(rows: list[dict]) -> list[str]:
    out = [
        "| solver | ground truth found | missed | median error | p99 error | solutions / problem "
        "| spurious |",
        "|---|---:|---:|---:|---:|---:|---:|",
    ]
    for r in rows:
        if "unavailable" in r:
            continue
        out.append(
            f"| {r['solver']} | {format_found(r)} | {r['missed']} | {format_exp(r['median'])} | "
            f"{format_exp(r['p99'])} | {r['mean_solutions']:.3f} | {r['spurious']} |"
        )
    return out


def _protocol_section(protocol: str, rows: list[dict], rec: dict[str, Any]) -> list[str]:
    title = PROTOCOL_TITLES.get(protocol, protocol)
    single = ", ".join(f"`{s}`" for s in SINGLE)
    return [
        f"## {title}",
        "",
        f"{rec['n']} problems (seed {rec['seed']}); {single} on the first {rec['single']}.",
        "",
        *_time_table(rows),
        "",
        f"In this run the C export (`{C_EXPORT}`) takes **{same_run_ratio(rows)}** the time of "
        f"`{POSELIB_CPP}` per problem.",
        "",
        *_accuracy_table(rows),
        "",
    ]


def render_page(rec: dict[str, Any]) -> str:
    """The Markdown (MyST) page for the record ``rec``."""
    intro = INTRO.format(
        rot=format_tolerance(ROTATION_TOLERANCE),
        cen=format_tolerance(CENTRE_TOLERANCE),
        ray=format_tolerance(RAY_TOLERANCE),
        command=rec["command"],
        render=RENDER_COMMAND,
    )
    lines = [
        f"<!-- Generated by `{RENDER_COMMAND}` from benchmarks.json. Do not edit. -->",
        "",
        intro,
        "## The run",
        "",
        *_run_table(rec),
        "",
    ]
    for protocol, rows in rec["protocols"].items():
        lines += _protocol_section(protocol, rows, rec)
    return "\n".join(lines).rstrip() + "\n"
