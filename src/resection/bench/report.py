"""The benchmark's outputs: a JSON record of one run, a text table, the page ``benchmarks.md``.

Every figure on the page comes from the record (:func:`render_page`); the record carries the
machine, compilers, build flags, versions and date it was measured with (:func:`record`).
"""

from __future__ import annotations

import datetime
import json
import math
import os
import platform
from importlib import metadata
from pathlib import Path
from typing import Any

from resection import c_export, compiled
from resection.bench.native import BUILD_FLAGS, compiler_version, cxx_compiler
from resection.bench.runner import C_EXPORT, POSELIB_CPP, POSELIB_LOOP

FORMAT = 1
PACKAGES = ("numpy", "poselib", "opencv-python-headless", "resection")
PROTOCOL_TITLES = {
    "poselib": "PoseLib's protocol (random rotation, 70° field of view, depths 0.1–10)",
    "aerial": "Aerial protocol (near-nadir frame camera over flat terrain, UTM-sized coordinates)",
}


def _processor() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text(encoding="utf-8").splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def _version(package: str) -> str | None:
    try:
        return metadata.version(package)
    except metadata.PackageNotFoundError:
        return None


def machine() -> dict[str, Any]:
    """What the run was measured on: processor, cores and their load (1, 5, 15 min) at the end
    of the run, OS, Python, packages, compilers."""
    return {
        "processor": _processor(),
        "cpus": os.cpu_count(),
        # other work on the machine slows every solver: timings are comparable within a run
        "load_average": [round(x, 2) for x in os.getloadavg()],
        "niceness": os.nice(0),
        "platform": platform.platform(),
        "python": platform.python_version(),
        "packages": {p: _version(p) for p in PACKAGES},
        "c_compiler": compiler_version(c_export.compiler()),
        "cxx_compiler": compiler_version(cxx_compiler()),
        "compiled_backend": compiled.available(),
    }


def _finite(value: Any) -> Any:
    """NaN (no matched solution) as ``null``: the record is strict JSON."""
    return None if isinstance(value, float) and not math.isfinite(value) else value


def record(
    command: str, n: int, seed: int, single: int, results: dict[str, list[dict]], seconds: float
) -> dict[str, Any]:
    """The JSON record of one run: ``results`` maps each protocol to :func:`runner.run`'s rows."""
    return {
        "format": FORMAT,
        "command": command,
        "date": datetime.datetime.now(datetime.UTC).strftime("%Y-%m-%dT%H:%M:%SZ"),
        "n": n,
        "seed": seed,
        "single": single,
        "wall_seconds": round(seconds, 1),
        "machine": machine(),
        "build_flags": {k: list(v) for k, v in BUILD_FLAGS.items()},
        "protocols": {
            p: [{k: _finite(v) for k, v in row.items()} for row in rows]
            for p, rows in results.items()
        },
    }


def write(path: Path, rec: dict[str, Any]) -> None:
    """Write the record as indented strict JSON."""
    text = json.dumps(rec, indent=1, ensure_ascii=False, allow_nan=False)
    Path(path).write_text(text + "\n", encoding="utf-8")


def read(path: Path) -> dict[str, Any]:
    """A record written by :func:`write`; ``ValueError`` if it is not one."""
    rec = json.loads(Path(path).read_text(encoding="utf-8"))
    if not isinstance(rec, dict) or rec.get("format") != FORMAT:
        raise ValueError(f"{path}: not a benchmark record of format {FORMAT}")
    return rec


# ------------------------------------------------------------------------------ formatting


def format_time(ns: float) -> str:
    return f"{ns / 1000:.1f} µs" if ns >= 10_000 else f"{ns:.0f} ns"


def format_exp(x: float | None) -> str:
    return "–" if x is None or not math.isfinite(x) else f"{x:.2e}"


def format_found(row: dict) -> str:
    pct = 100 * row["found"]
    return f"{pct:.0f} %" if row["missed"] == 0 else f"{pct:.4f} %"


def format_ratio(a: float | None, b: float | None) -> str:
    """a / b as "1.58×" (two significant digits below 0.1), "–" if either is missing."""
    if a is None or b is None:
        return "–"
    r = a / b
    return f"{r:.2f}×" if r >= 0.1 else f"{r:.2g}×"


def format_tolerance(x: float) -> str:
    """1e-06 as "1e-6"."""
    mantissa, exponent = f"{x:.0e}".split("e")
    return f"{mantissa}e{int(exponent)}"


def same_run_ratio(rows: list[dict]) -> str:
    """C export time / ``poselib::p3p`` time in this run, "–" if either did not run."""
    ns = {r["solver"]: r["ns"] for r in rows if "ns" in r}
    return format_ratio(ns.get(C_EXPORT), ns.get(POSELIB_CPP))


def table(rows: list[dict], protocol: str, n: int) -> str:
    """Text table of :func:`runner.run`'s rows, then the ratio C export / PoseLib C++.

    "speed vs poselib loop" = (PoseLib Python loop time) / (row's time); "time vs poselib C++"
    = (row's time) / (PoseLib's compiled solver's time).
    """
    ns = {r["solver"]: r["ns"] for r in rows if "ns" in r}
    loop, cpp = ns.get(POSELIB_LOOP), ns.get(POSELIB_CPP)
    lines = [
        f"protocol {protocol}, N = {n}",
        "| solver | problems | time/problem | speed vs poselib loop | time vs poselib C++ | "
        "GT found | missed | median rot. err | p99 rot. err | mean #sol | spurious |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        if "unavailable" in r:
            lines.append(f"| {r['solver']} | not run: {r['unavailable']} |" + " |" * 9)
            continue
        lines.append(
            f"| {r['solver']} | {r['n']} | {r['ns']:.0f} ns | "
            f"{format_ratio(loop, r['ns'])} | {format_ratio(r['ns'], cpp)} | "
            f"{100 * r['found']:.5f} % | {r['missed']} | {format_exp(r['median'])} | "
            f"{format_exp(r['p99'])} | {r['mean_solutions']:.4f} | {r['spurious']} |"
        )
    lines.append(
        f"\n{C_EXPORT} / {POSELIB_CPP}, same run: {same_run_ratio(rows)} the time per solve"
    )
    return "\n".join(lines)
