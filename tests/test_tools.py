"""The tools the suite needs (tests/helpers.py TOOLS): a missing one skips a test, saying what to
install, except under CI=true, where it fails it; no test skips on its own for a missing tool."""

from __future__ import annotations

import re
from pathlib import Path

import helpers
import pytest

TESTS = Path(__file__).parent
#: Skips that no install can mend (the processor, the operating system), by file.
LEGITIMATE_SKIPS = {
    "test_bench_harness.py": 'pytest.skip(f"{flags} not available here',  # the CPU's features
    "test_hardening.py": 'Path("/dev/zero").exists()',  # the operating system
    "test_cli_output.py": "not FULL.exists()",  # likewise
    "test_formats.py": 'Path("/dev/zero").exists()',  # likewise
}


@pytest.fixture
def missing(monkeypatch: pytest.MonkeyPatch) -> str:
    monkeypatch.setitem(helpers.TOOLS, "singular", (lambda: None, "Singular (apt-get install X)"))
    return "singular"


def test_a_missing_tool_skips_outside_ci(missing: str, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(helpers, "IN_CI", False)
    with pytest.raises(pytest.skip.Exception, match=r"Singular \(apt-get install X\) is missing"):
        helpers.require("compiler", missing)


def test_a_missing_tool_fails_under_ci(missing: str, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(helpers, "IN_CI", True)
    with pytest.raises(pytest.fail.Exception, match=r"CI=true and Singular .* is missing"):
        helpers.require(missing)


def test_every_tool_named_by_a_test_is_registered() -> None:
    named = set()
    for path in TESTS.glob("test_*.py"):
        if path.name == Path(__file__).name:
            continue
        for call in re.findall(r"(?:needs|require)\(([^)]*)\)", path.read_text(encoding="utf-8")):
            named |= set(re.findall(r'"([^"]+)"', call))
    assert named, "no test names a tool"
    assert named <= set(helpers.TOOLS), sorted(named - set(helpers.TOOLS))


def test_no_test_skips_on_its_own_for_a_missing_tool() -> None:
    pattern = re.compile(r"pytest\.skip\(|importorskip\(|mark\.skipif\(")
    found = []
    for path in sorted(TESTS.glob("test_*.py")):
        for number, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
            allowed = LEGITIMATE_SKIPS.get(path.name, "\0")
            if pattern.search(line) and allowed not in line and path.name != Path(__file__).name:
                found.append(f"{path.name}:{number}: {line.strip()}")
    assert not found, "skip through helpers.require / absent instead:\n" + "\n".join(found)


@pytest.mark.skipif(not helpers.IN_CI, reason="only CI must have every tool")
def test_under_ci_every_tool_is_here() -> None:
    missing = [what for present, what in helpers.TOOLS.values() if not present()]
    assert not missing, missing
