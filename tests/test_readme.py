"""README promises: the three commands (and CI runs the same), a verdict table identical to the
registry's, links that lead somewhere, and a length a user reads."""

import re
from pathlib import Path

import numpy as np
import pytest

from derivations.verdicts import markdown_table, registry

ROOT = Path(__file__).resolve().parent.parent
README = ROOT / "README.md"
CI = ROOT / ".ci" / "run"


def _text() -> str:
    return README.read_text(encoding="utf-8")


def _block(text: str) -> str:
    m = re.search(r"<!-- verdicts:begin -->\n(.*?)\n<!-- verdicts:end -->", text, re.S)
    assert m, "README has no verdict table block"
    return m.group(1).strip()


def _three_commands(text: str) -> list[str]:
    """The README's set-up / main job / tests block: the last command of each line."""
    m = re.search(r"## Set-up, main job, tests\n+```bash\n(.*?)\n```", text, re.S)
    assert m, "README has no set-up / main job / tests block"
    lines = [line.split("#")[0].strip() for line in m.group(1).splitlines()]
    return [line.split("&&")[-1].strip() for line in lines if line]


def test_readme_verdict_table_matches_registry() -> None:
    assert _block(_text()) == markdown_table(registry())


def test_readme_lists_the_three_commands_in_order() -> None:
    assert _three_commands(_text()) == [
        "python -m pip install -r environment.txt",
        "python -m derivations",
        "pytest",
    ]


def test_readme_gives_the_quick_loop_with_a_registered_marker() -> None:
    quick = re.findall(r'^pytest -m "not (\w+)" +# quick: ', _text(), re.M)
    assert quick == ["slow"]
    pyproject = (ROOT / "pyproject.toml").read_text(encoding="utf-8")
    assert re.search(r'^\s*"slow: ', pyproject, re.M), "the marker is not registered"


def test_ci_runs_the_readme_commands_in_the_same_order() -> None:
    ci = [line.strip() for line in CI.read_text(encoding="utf-8").splitlines()]
    positions = [ci.index(cmd) if cmd in ci else -1 for cmd in _three_commands(_text())]
    assert -1 not in positions, f".ci/run lacks a README command: {positions}"
    assert positions == sorted(positions), positions


def test_readme_links_resolve() -> None:
    targets = re.findall(r"\]\(([^)#\s]+)(?:#[^)]*)?\)", _text())
    assert targets
    missing = [t for t in targets if "://" not in t and not (ROOT / t).exists()]
    assert not missing, missing


def test_readme_is_for_users_not_a_manual() -> None:
    assert len(_text().splitlines()) <= 200


def _points(name: str) -> tuple[np.ndarray, np.ndarray]:
    table = np.loadtxt(ROOT / "examples" / name, comments="#", usecols=range(1, 6), ndmin=2)
    return table[:, :2], table[:, 2:]


def test_readme_python_quick_start_runs_on_the_examples(capsys: pytest.CaptureFixture[str]) -> None:
    m = re.search(r"### Solving resections\n.*?```python\n(.*?)\n```", _text(), re.S)
    assert m, "README has no Python quick start"
    image_points, object_points = _points("three_points.txt")
    more_image_points, more_object_points = _points("eight_points.txt")
    names = {
        "image_points": image_points,
        "object_points": object_points,
        "images": np.stack([image_points] * 2),
        "objects": np.stack([object_points] * 2),
        "more_image_points": more_image_points,
        "more_object_points": more_object_points,
        "camera_constant": 152.4,
    }
    exec(compile(m.group(1), "README.md", "exec"), names)
    assert len(names["poses"]) == 4 and names["fit"].converged  # as examples/ documents
    assert names["batch"].count.tolist() == [4, 4]
    assert capsys.readouterr().out  # the snippet prints what it promises
