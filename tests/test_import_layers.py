"""The import layers of pyproject.toml ``[tool.importlinter]``, checked by ``lint-imports``:
derivations (sympy) → the generator → resection (numpy), and no cycle inside resection.

Beside tests/test_runtime_isolation.py, which imports every runtime module with sympy and
derivations blocked: that one sees what is imported at run time, this one every import
statement, including those inside functions.
"""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
#: the script of this interpreter's environment first (a venv need not be activated)
BESIDE = Path(sys.executable).with_name("lint-imports")
LINT_IMPORTS = str(BESIDE) if BESIDE.exists() else shutil.which("lint-imports")


@pytest.mark.needs("lint-imports")
def test_import_contracts_are_kept() -> None:
    out = subprocess.run(
        [LINT_IMPORTS, "--no-cache"], cwd=ROOT, capture_output=True, text=True, timeout=300
    )
    assert out.returncode == 0, out.stdout + out.stderr
    assert "0 broken" in out.stdout, out.stdout
