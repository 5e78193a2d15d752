"""Shared fixtures, the markers by cost, the hypothesis profiles and the tools a test needs.

Markers (``pytest -m "not slow"`` is the quick loop; see notebooks/maintaining.md):
``slow`` tests take about half a second or more each (marked where they are defined; whole
notebooks in :data:`SLOW_NOTEBOOKS`); ``notebook`` every cell of a lecture notebook under
nbval; ``book``, ``native``, ``symbolic`` by module (:data:`MODULE_MARKS`);
``needs("tool", …)`` names what a test needs from :data:`helpers.TOOLS`: missing, it skips,
or fails under CI=true.

Hypothesis profiles: ``ci`` (the full example counts; the default under CI=true) and ``dev``
(a quarter of them, at least 10; the default elsewhere); ``--hypothesis-profile=ci`` chooses
one. Tests size their ``max_examples`` with :func:`helpers.examples`.
"""

from __future__ import annotations

import functools
import importlib
from pathlib import Path

import pytest
from helpers import IN_CI, require
from hypothesis import settings

import resection
from resection import cli as cli_module
from resection import solver

# the module of resection.resect (the n-point resection)
resect_module = importlib.import_module("resection.n_point")

settings.register_profile("ci", max_examples=100)
settings.register_profile("dev", max_examples=25)
settings.load_profile("ci" if IN_CI else "dev")

#: Notebooks whose run takes more than about 20 s of CPU: every cell of them is ``slow``.
SLOW_NOTEBOOKS = {
    "04_groebner_dixon.ipynb",
    "06_code_generation.ipynb",
    "07_beyond_three_points.ipynb",
    "09_appendix_solver_engineering.ipynb",
}
#: Markers of whole test modules: what kind of work their tests do.
MODULE_MARKS = {
    "test_book.py": ("book",),
    "test_c_export.py": ("native",),
    "test_c_batch.py": ("native",),
    "test_bench_harness.py": ("native",),
    "test_bench_poselib_cpp.py": ("native",),
    "test_elimination.py": ("symbolic",),
    "test_codegen.py": ("symbolic",),
    "test_alignment.py": ("symbolic",),
    "test_eqs_1_12.py": ("symbolic",),
    "test_eqs_13_16.py": ("symbolic",),
    "test_printed.py": ("symbolic",),
    "test_printed_latex.py": ("symbolic",),
    "test_cayley.py": ("symbolic",),
    "test_exact.py": ("symbolic",),
}


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    for item in items:
        name = Path(str(item.fspath)).name
        if name.endswith(".ipynb"):
            item.add_marker(pytest.mark.notebook)
            if name in SLOW_NOTEBOOKS:
                item.add_marker(pytest.mark.slow)
        for mark in MODULE_MARKS.get(name, ()):
            item.add_marker(getattr(pytest.mark, mark))


def pytest_runtest_setup(item: pytest.Item) -> None:
    for mark in item.iter_markers("needs"):
        require(*mark.args)


@pytest.fixture(params=["compiled", "numpy"])
def both_backends(request: pytest.FixtureRequest, monkeypatch: pytest.MonkeyPatch) -> str:
    """Run a test once per P3P backend: ``resection.p3p`` and ``resection.p3p_batch`` (also
    as ``resect`` and the CLI call them) are bound to the compiled C solver, then to the numpy
    kernels (an explicit ``backend=`` argument still wins). Modules opt in with
    ``pytestmark = usefixtures("both_backends")``.
    """
    if request.param == "compiled":
        require("compiled")
    for module, name in ((solver, "p3p"), (solver, "p3p_batch"), (resect_module, "resect")):
        bound = functools.partial(getattr(module, name), backend=request.param)
        monkeypatch.setattr(resection, name, bound)
        # and where the runtime imported them itself (the CLI); resect passes its own
        # ``backend`` to its P3P step, so it is bound itself
        if hasattr(cli_module, name):
            monkeypatch.setattr(cli_module, name, bound)
    return request.param
