"""Committed notebooks carry no volatile metadata (notebooks/maintaining.md): re-running a
notebook whose lesson did not change must not change its file."""

from __future__ import annotations

import copy
import importlib.util
import json
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
NOTEBOOKS = sorted((ROOT / "notebooks").glob("*.ipynb"))


def _tool():
    spec = importlib.util.spec_from_file_location("ci_notebooks", ROOT / ".ci" / "notebooks.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


notebooks = _tool()


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.name)
def test_committed_notebook_has_no_volatile_metadata(path: Path) -> None:
    found = notebooks.volatile_metadata(json.loads(path.read_text(encoding="utf-8")))
    assert not found, f"{path.name}: run `python .ci/notebooks.py {path.relative_to(ROOT)}`\n" + (
        "\n".join(found)
    )


def _executed_notebook() -> dict:
    stamp = "2026-01-02T03:04:05.678901Z"
    return {
        "metadata": {"kernelspec": {"name": "python3"}, "language_info": {"name": "python"}},
        "cells": [
            {"cell_type": "markdown", "metadata": {"tags": ["remove-cell"]}, "source": "x"},
            {
                "cell_type": "code",
                "metadata": {"execution": {"iopub.execute_input": stamp}, "tags": ["hide-input"]},
                "outputs": [{"output_type": "stream", "text": "ran at " + stamp}],
                "source": "print(1)",
            },
            {"cell_type": "code", "metadata": {"ExecuteTime": {"end_time": stamp}}, "outputs": []},
        ],
    }


def test_timestamps_are_found_and_stripped_and_nothing_else_is_touched() -> None:
    nb = _executed_notebook()
    assert notebooks.volatile_metadata(nb) == [
        "cell 2: metadata.execution",
        "cell 3: metadata.ExecuteTime",
    ]
    kept = copy.deepcopy(nb)
    notebooks.strip(nb)
    assert notebooks.volatile_metadata(nb) == []
    del kept["cells"][1]["metadata"]["execution"], kept["cells"][2]["metadata"]["ExecuteTime"]
    assert nb == kept  # tags, outputs (even one that prints a time) and sources unchanged


def test_a_timestamp_under_another_metadata_key_is_reported_not_deleted() -> None:
    nb = _executed_notebook()
    nb["metadata"]["exported"] = {"at": "2026-01-02 03:04"}
    notebooks.strip(nb)
    assert notebooks.volatile_metadata(nb) == ["notebook: metadata.exported.at"]


@pytest.mark.slow
def test_execute_writes_outputs_without_timestamps(tmp_path: Path) -> None:
    import nbformat

    path = tmp_path / "lesson.ipynb"
    nb = nbformat.v4.new_notebook()
    nb.cells = [nbformat.v4.new_code_cell("print(6 * 7)", metadata={"tags": ["hide-input"]})]
    nbformat.write(nb, path)
    notebooks.execute(path)
    done = json.loads(path.read_text(encoding="utf-8"))
    assert "".join(done["cells"][0]["outputs"][0]["text"]) == "42\n"
    assert done["cells"][0]["metadata"] == {"tags": ["hide-input"]}
    assert notebooks.volatile_metadata(done) == []


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.name)
def test_committed_notebook_shows_no_stray_output(path: Path) -> None:
    found = notebooks.stray_outputs(json.loads(path.read_text(encoding="utf-8")))
    assert not found, f"{path.name}: fix the cause, then re-execute it\n" + "\n".join(found)


@pytest.mark.parametrize(
    ("output", "expected"),
    [
        ({"output_type": "stream", "name": "stderr", "text": "x: RuntimeWarning"}, "stderr"),
        ({"output_type": "stream", "name": "stdout", "text": "in /tmp/abc/x.c"}, "path"),
        (
            {"output_type": "execute_result", "data": {"text/plain": ["'/home/u/f.py'"]}},
            "path",
        ),
        ({"output_type": "stream", "name": "stdout", "text": "ratio 1/tmp 0.5 a/work/b"}, None),
    ],
)
def test_stray_outputs_are_found(output: dict, expected: str | None) -> None:
    nb = {"metadata": {}, "cells": [{"cell_type": "code", "outputs": [output], "source": ""}]}
    found = notebooks.stray_outputs(nb)
    if expected is None:
        assert found == []
    else:
        assert len(found) == 1 and expected in found[0], found
