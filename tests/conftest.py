"""Shared fixtures."""

from __future__ import annotations

import functools
import importlib

import pytest

import resection
from resection import cli as cli_module
from resection import compiled, solver

# the module of resection.resect (the n-point resection)
resect_module = importlib.import_module("resection.n_point")


@pytest.fixture(params=["compiled", "numpy"])
def both_backends(request: pytest.FixtureRequest, monkeypatch: pytest.MonkeyPatch) -> str:
    """Run a test once per P3P backend: ``resection.p3p`` and ``resection.p3p_batch`` (also
    as ``resect`` and the CLI call them) are bound to the compiled C solver, then to the numpy
    kernels (an explicit ``backend=`` argument still wins). Modules opt in with
    ``pytestmark = usefixtures("both_backends")``.
    """
    if request.param == "compiled" and not compiled.available():
        pytest.skip(f"compiled backend not available: {compiled.reason()}")
    for module, name in ((solver, "p3p"), (solver, "p3p_batch"), (resect_module, "resect")):
        bound = functools.partial(getattr(module, name), backend=request.param)
        monkeypatch.setattr(resection, name, bound)
        # and where the runtime imported them itself (the CLI); resect passes its own
        # ``backend`` to its P3P step, so it is bound itself
        if hasattr(cli_module, name):
            monkeypatch.setattr(cli_module, name, bound)
    return request.param
