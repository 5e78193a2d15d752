"""Re-execute notebooks and strip their volatile metadata (see notebooks/maintaining.md).

    python .ci/notebooks.py --execute notebooks/03_scale_factor_system.ipynb   # re-run + strip
    python .ci/notebooks.py notebooks/*.ipynb                                # strip only
    python .ci/notebooks.py --check notebooks/*.ipynb                        # report, exit 1

Every mode also reports stray outputs (text on stderr, paths of this machine): they need a
fix in the code or the cell, not a strip.

Volatile is what changes on every run although the lesson did not: the execution timestamps
Jupyter writes into each cell's metadata (``execution``, ``ExecuteTime``), and any other
metadata string that holds a date and time. Outputs and execution counts are kept: nbval
compares the outputs, and a notebook executed top to bottom numbers its cells the same way
every time.
"""

from __future__ import annotations

import argparse
import re
import sys
from pathlib import Path
from typing import Any

#: cell metadata keys written by Jupyter, JupyterLab's execute-time extension and papermill
VOLATILE_CELL_KEYS = ("execution", "ExecuteTime", "papermill")
#: notebook metadata keys of the same kind
VOLATILE_NOTEBOOK_KEYS = ("papermill", "widgets")
TIMESTAMP = re.compile(r"\d{4}-\d\d-\d\d[T ]\d\d:\d\d")
#: an absolute path of the machine that ran the notebook (a warning's file name, a temp dir)
MACHINE_PATH = re.compile(r"(?<![\w.])/(?:home|tmp|work|check|root|Users|private|var)/[\w./-]+")
#: a cell may run this long before the execution is abandoned (seconds)
CELL_TIMEOUT = 1200


def _timestamps(value: Any, path: str) -> list[str]:
    """Paths below ``value`` whose string holds a date and time."""
    if isinstance(value, str):
        return [path] if TIMESTAMP.search(value) else []
    if isinstance(value, dict):
        return [p for k, v in value.items() for p in _timestamps(v, f"{path}.{k}")]
    if isinstance(value, list):
        return [p for i, v in enumerate(value) for p in _timestamps(v, f"{path}[{i}]")]
    return []


def volatile_metadata(nb: dict[str, Any]) -> list[str]:
    """Where the notebook ``nb`` (parsed JSON) carries volatile metadata, e.g.
    ``"cell 3: metadata.execution"``; empty when it carries none."""
    found = [f"notebook: metadata.{k}" for k in VOLATILE_NOTEBOOK_KEYS if k in nb["metadata"]]
    found += [f"notebook: {p}" for p in _timestamps(nb["metadata"], "metadata")]
    for n, cell in enumerate(nb["cells"], 1):
        meta = cell.get("metadata", {})
        found += [f"cell {n}: metadata.{k}" for k in VOLATILE_CELL_KEYS if k in meta]
        rest = {k: v for k, v in meta.items() if k not in VOLATILE_CELL_KEYS}
        found += [f"cell {n}: {p}" for p in _timestamps(rest, "metadata")]
        for o, out in enumerate(cell.get("outputs", []), 1):
            found += [f"cell {n}: {p}" for p in _timestamps(out.get("metadata", {}), f"output {o}")]
    return list(dict.fromkeys(found))


def stray_outputs(nb: dict[str, Any]) -> list[str]:
    """Outputs no lesson means to show: text on stderr (a warning that slipped through, which
    names the file of the machine that ran it) and absolute paths of that machine. Both differ
    between machines, so nbval would fail on a clean clone elsewhere."""
    found = []
    for n, cell in enumerate(nb["cells"], 1):
        for o, out in enumerate(cell.get("outputs", []), 1):
            if out.get("output_type") == "stream" and out.get("name") == "stderr":
                found.append(f"cell {n}: output {o}: text on stderr")
            text = out.get("text", "")
            for value in out.get("data", {}).values():
                text += value if isinstance(value, str) else "".join(value)
            text = text if isinstance(text, str) else "".join(text)
            if MACHINE_PATH.search(text):
                found.append(f"cell {n}: output {o}: a path of this machine")
    return list(dict.fromkeys(found))


def strip(nb: dict[str, Any]) -> dict[str, Any]:
    """``nb`` without the volatile keys (in place; also returned). Timestamps under other keys
    are left for :func:`volatile_metadata` to report: they need a look, not a blind delete."""
    for k in VOLATILE_NOTEBOOK_KEYS:
        nb["metadata"].pop(k, None)
    for cell in nb["cells"]:
        for k in VOLATILE_CELL_KEYS:
            cell.get("metadata", {}).pop(k, None)
    return nb


def execute(path: Path) -> None:
    """Run every cell of the notebook at ``path`` in its own folder and write it back stripped."""
    import nbformat
    from nbclient import NotebookClient

    nb = nbformat.read(path, as_version=4)
    client = NotebookClient(
        nb, timeout=CELL_TIMEOUT, record_timing=False, resources={"metadata": {"path": path.parent}}
    )
    client.execute()
    nbformat.write(strip(nb), path)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python .ci/notebooks.py", description=__doc__)
    parser.add_argument("notebooks", nargs="+", type=Path)
    mode = parser.add_mutually_exclusive_group()
    mode.add_argument("--execute", action="store_true", help="re-execute, then strip")
    mode.add_argument("--check", action="store_true", help="only report; exit 1 if any found")
    args = parser.parse_args(argv)
    import nbformat

    status = 0
    for path in args.notebooks:
        if args.execute:
            execute(path)
        nb = nbformat.read(path, as_version=4)
        for where in stray_outputs(nb):  # needs a fix in the code or the cell, then a re-run
            print(f"{path}: {where}", file=sys.stderr)
            status = 1
        if args.check:
            for where in volatile_metadata(nb):
                print(f"{path}: {where}", file=sys.stderr)
                status = 1
            continue
        nbformat.write(strip(nb), path)
        for where in volatile_metadata(nb):  # what strip() leaves: timestamps elsewhere
            print(f"{path}: {where}: still volatile, remove by hand", file=sys.stderr)
            status = 1
    return status


if __name__ == "__main__":
    raise SystemExit(main())
