"""The guard of the compiled extensions: each is used only if built from the generated file
installed next to it.

``setup.py`` embeds in each extension the SHA-256 of the generated file it was compiled from
(``SOURCE_DIGEST``). After ``python -m derivations`` regenerates that file the build is stale:
it is refused with one ``RuntimeWarning``, and the numpy path runs instead. An extension that
is simply not built (no C compiler at install time) is refused without a warning.
"""

from __future__ import annotations

import hashlib
import importlib
import warnings
from pathlib import Path
from types import ModuleType

_REBUILD = "re-run `pip install -e .` to rebuild it"


class BuiltExtension:
    """The extension ``module`` built from ``source``; ``role`` names it in the warning
    ("compiled P3P backend"). The verdict is taken once, on first use, and kept."""

    def __init__(self, module: str, source: Path, role: str) -> None:
        self.module, self.source, self.role = module, source, role
        self._verdict: tuple[ModuleType | None, str] | None = None

    def digest(self) -> str | None:
        """SHA-256 (hex) of :attr:`source`, or ``None`` if the file is missing."""
        try:
            return hashlib.sha256(self.source.read_bytes()).hexdigest()
        except OSError:
            return None

    def load(self) -> tuple[ModuleType | None, str]:
        """(extension, "") if it is built from the current source, else (None, why not)."""
        try:
            ext = importlib.import_module(self.module)
        except ImportError as exc:
            return None, (
                f"the compiled extension {self.module} is not built ({exc}); install with a C "
                "compiler present (`pip install -e .`) to build it"
            )
        expected = self.digest()
        if expected is None:
            return None, f"cannot verify {self.module}: {self.source} is missing"
        built = getattr(ext, "SOURCE_DIGEST", None)
        if built != expected:
            return None, (
                f"stale build: {self.module} was compiled from {self.source.name} with SHA-256 "
                f"{built}, but the file now has {expected} (regenerated since); {_REBUILD}"
            )
        return ext, ""

    def state(self) -> tuple[ModuleType | None, str]:
        """The kept verdict of :meth:`load`; warns once where a built extension is refused."""
        if self._verdict is None:
            self._verdict = self.load()
            module, why = self._verdict
            if module is None and not why.startswith("the compiled extension"):
                # stacklevel 3: the warning names the caller of available(), solve_batch(), ...
                message = f"resection: {self.role} disabled, {why}"
                warnings.warn(message, RuntimeWarning, stacklevel=3)
        return self._verdict
