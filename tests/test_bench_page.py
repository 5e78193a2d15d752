"""notebooks/benchmarks.md is the committed benchmark record rendered, nothing typed: the test
re-renders notebooks/benchmarks.json and compares (compare-or-update: ``--update`` is not a
pytest option, so after a new run re-render with the command in ``page.RENDER_COMMAND``)."""

from __future__ import annotations

import copy
import json
from pathlib import Path

import pytest

from resection.bench import cli, page, report
from resection.bench.runner import C_EXPORT, POSELIB_CPP

ROOT = Path(__file__).resolve().parent.parent
RECORD = ROOT / "notebooks" / "benchmarks.json"
PAGE = ROOT / "notebooks" / "benchmarks.md"


def test_committed_page_is_the_committed_record_rendered() -> None:
    rendered = page.render_page(report.read(RECORD))
    assert PAGE.read_text(encoding="utf-8") == rendered, f"re-render: {page.RENDER_COMMAND}"


def test_record_holds_every_protocol_with_the_machine_and_build_flags() -> None:
    rec = report.read(RECORD)
    assert set(rec["protocols"]) == {"poselib", "aerial"}
    assert rec["build_flags"]["c"] and rec["machine"]["processor"] and rec["date"]
    for rows in rec["protocols"].values():
        names = {r["solver"] for r in rows}
        assert {C_EXPORT, POSELIB_CPP} <= names


def _record() -> dict:
    row = {"solver": C_EXPORT, "n": 10, "ns": 300.0, "found": 0.9, "missed": 1}
    row |= {"median": 5e-16, "p99": 1e-13, "mean_solutions": 1.5, "spurious": 0}
    peer = row | {"solver": POSELIB_CPP, "ns": 200.0, "spurious": 2}
    rec = report.record("python -m resection.bench -n 10", 10, 0, 5, {"poselib": [row, peer]}, 1.0)
    return json.loads(json.dumps(rec))  # as read back from the file


def test_every_figure_comes_from_the_record() -> None:
    rec = _record()
    text = page.render_page(rec)
    assert "**1.50×** the time of" in text  # 300 / 200 ns, the same-run ratio
    assert "| 300 ns |" in text and "| 200 ns |" in text and "| 90.0000 % | 1 |" in text
    changed = copy.deepcopy(rec)
    changed["protocols"]["poselib"][0]["ns"] = 400.0
    assert "**2.00×** the time of" in page.render_page(changed)


def test_a_solver_that_did_not_run_is_stated() -> None:
    rec = _record()
    rec["protocols"]["poselib"][1] = {"solver": POSELIB_CPP, "unavailable": "no C++ compiler"}
    text = page.render_page(rec)
    assert f"| {POSELIB_CPP} | not run: no C++ compiler |" in text
    assert "**–** the time of" in text


def test_render_command_writes_the_page(tmp_path: Path) -> None:
    source, out = tmp_path / "r.json", tmp_path / "r.md"
    report.write(source, _record())
    assert cli.main(["--render", str(source), "--output", str(out)]) == 0
    assert out.read_text(encoding="utf-8") == page.render_page(report.read(source))


def test_a_file_that_is_not_a_record_is_refused(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    bad = tmp_path / "bad.json"
    bad.write_text('{"format": 99}', encoding="utf-8")
    assert cli.main(["--render", str(bad)]) == 2
    assert f"{bad}: cannot render" in capsys.readouterr().err


def test_record_is_strict_json_without_nan(tmp_path: Path) -> None:
    rec = _record()
    rec["protocols"]["poselib"][0]["median"] = float("nan")  # no matched solution at all
    rec = report.record(rec["command"], 10, 0, 5, rec["protocols"], 1.0)
    report.write(tmp_path / "r.json", rec)
    text = (tmp_path / "r.json").read_text(encoding="utf-8")
    assert "NaN" not in text and json.loads(text)["protocols"]["poselib"][0]["median"] is None


@pytest.mark.parametrize(
    "argv", [["--seed", "-1"], ["--single", "0"], ["-n", "0"], ["--single", "-5"], ["-n", "x"]]
)
def test_bad_benchmark_arguments_are_a_usage_error(argv: list[str], capsys) -> None:
    from resection.bench import cli

    with pytest.raises(SystemExit) as stop:
        cli.main(argv)
    assert stop.value.code == 2
    err = capsys.readouterr().err
    assert "error:" in err and "Traceback" not in err
