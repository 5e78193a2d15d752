"""``python -m resection.bench``: run the benchmark, write its JSON record, render the page."""

from __future__ import annotations

import argparse
import shlex
import sys
import time
from pathlib import Path

from resection.bench import page, report
from resection.bench.problems import PROTOCOLS
from resection.bench.runner import run
from resection.cli import guarded

DESCRIPTION = """\
Random P3P problems with known ground truth (protocols: poselib, aerial), solved by
resection.p3p and resection.p3p_batch (compiled and numpy backends), the generated C export in
a C loop, PoseLib's poselib::p3p in a C++ loop, and poselib.p3p and cv2.solveP3P in Python
loops, all on the same problems in one run. Prints a table per protocol; --json FILE writes
the record (results, machine, build flags, date) that --render turns into benchmarks.md.
Timings on a shared machine are noisy: compare the ratios within one run.
"""


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="python -m resection.bench", description=DESCRIPTION)
    parser.add_argument("-n", type=int, default=100_000, help="problems per protocol")
    parser.add_argument("--protocol", choices=[*PROTOCOLS, "both"], default="both")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--single", type=int, default=2_000, help="problems for resection.p3p")
    parser.add_argument("--json", type=Path, metavar="FILE", help="write the run's record here")
    parser.add_argument(
        "--render", type=Path, metavar="FILE", help="render a record as Markdown (no run)"
    )
    parser.add_argument(
        "--output", type=Path, metavar="PAGE", help="with --render: write here, not to stdout"
    )
    return parser


def _render(source: Path, output: Path | None) -> int:
    try:
        text = page.render_page(report.read(source))
    except (OSError, ValueError, KeyError, TypeError) as e:
        print(f"{source}: cannot render: {e}", file=sys.stderr)
        return 2
    if output is None:
        sys.stdout.write(text)
    else:
        output.write_text(text, encoding="utf-8")
    return 0


def main(argv: list[str] | None = None) -> int:
    """Entry point; returns the exit status (2 for bad arguments, an unreadable record or
    output that cannot be written; a reader that goes away ends the run quietly)."""
    argv = sys.argv[1:] if argv is None else argv
    return guarded(lambda: _main(argv), sys.stdout, sys.stderr)


def _main(argv: list[str]) -> int:
    parser = _parser()
    args = parser.parse_args(argv)
    if args.render is not None:
        return _render(args.render, args.output)
    if args.n < 1 or args.single < 1 or args.seed < 0:
        parser.error("-n and --single must be at least 1, --seed at least 0")
    protocols = list(PROTOCOLS) if args.protocol == "both" else [args.protocol]
    start = time.perf_counter()
    results = {}
    for p in protocols:
        results[p] = run(args.n, p, args.seed, single=args.single)
        print(report.table(results[p], p, args.n), end="\n\n", flush=True)
    if args.json is not None:
        command = shlex.join(["python", "-m", "resection.bench", *argv])
        seconds = time.perf_counter() - start
        rec = report.record(command, args.n, args.seed, args.single, results, seconds)
        report.write(args.json, rec)
    return 0
