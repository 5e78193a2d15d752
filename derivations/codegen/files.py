"""Every generated file and its content; compare-or-update of the committed tree."""

from __future__ import annotations

from pathlib import Path

from derivations.codegen import classical
from derivations.codegen.build import build_source
from derivations.codegen.c_backend import c_header, c_source
from derivations.codegen.names import GENERATED, ROOT
from derivations.codegen.numpy_backend import constants_source, numpy_source


def outputs() -> dict[Path, str]:
    """Every generated file and its content (the P3P solver, the classical method, the build
    settings)."""
    return {
        GENERATED / "kernels.py": numpy_source(),
        GENERATED / "constants.py": constants_source(),
        GENERATED / "build.py": build_source(),
        GENERATED / "c" / "resection_p3p.h": c_header(),
        GENERATED / "c" / "resection_p3p.c": c_source(),
        **classical.outputs(),
    }


def generate(update: bool = True) -> list[str]:
    """Regenerate every generated file; return the paths whose content changed.

    With ``update=False`` nothing is written (compare only).
    """
    changed = []
    for path, text in outputs().items():
        old = path.read_text(encoding="utf-8") if path.exists() else None
        if old != text:
            changed.append(str(path.relative_to(ROOT)))
            if update:
                path.parent.mkdir(parents=True, exist_ok=True)
                path.write_text(text, encoding="utf-8")
    return changed
