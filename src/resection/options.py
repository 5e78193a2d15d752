"""Behaviour switches of the P3P solver, passed as an argument (``options=``), never global.

:func:`resection.p3p`, :func:`resection.p3p_batch` and :func:`resection.resect` take a
:class:`P3POptions`; ``None`` means the defaults. The compiled C solver implements the
defaults only (see :func:`resection.solver.resolve_backend`).
"""

from __future__ import annotations

import numbers
from dataclasses import dataclass

#: Rotation routes of the numpy driver: the alignment of eq. 6 (the C solver's route) or the
#: paper's normal equations of eq. 13 for the Cayley parameters (eqs. 13–15).
ROTATIONS = ("alignment", "cayley")


@dataclass(frozen=True)
class P3POptions:
    """How the numpy P3P driver computes the rotation (module docstring of
    :mod:`resection.solver`, steps 4–6).

    ``rotation``: "alignment" (eq. 6, R A = B; the default and the C solver's route) or
    "cayley" (the paper's eqs. 13–15, R = (I − S)⁻¹(I + S) from the normal equations).
    ``half_turn_remedy``: on the Cayley route, re-solve in a sign-flipped object frame where
    the rotation angle exceeds 120° (off only to show what it fixes). ``backward_tolerance``:
    on the Cayley route, the backward error (rad) above which the triad of eq. 6 is tried
    (``math.inf``: never). Invalid values are a ``ValueError`` naming the field.
    """

    rotation: str = "alignment"
    half_turn_remedy: bool = True
    backward_tolerance: float = 1e-12

    def __post_init__(self) -> None:
        if not isinstance(self.rotation, str) or self.rotation not in ROTATIONS:
            raise ValueError(f"rotation: {self.rotation!r:.40} is not one of {ROTATIONS}")
        if not isinstance(self.half_turn_remedy, bool):
            remedy = self.half_turn_remedy
            raise ValueError(f"half_turn_remedy: must be True or False, not {remedy!r}")
        tol = self.backward_tolerance
        try:  # (an int or Fraction beyond the float64 range overflows here)
            real = not isinstance(tol, bool) and isinstance(tol, numbers.Real) and float(tol) >= 0
        except OverflowError:
            real = False
        if not real:
            raise ValueError(f"backward_tolerance: must be a number ≥ 0 (or inf), not {tol!r:.40}")
        object.__setattr__(self, "backward_tolerance", float(tol))

    @property
    def is_default(self) -> bool:
        """Whether these are the defaults (the only options the compiled solver implements)."""
        return self == DEFAULT


DEFAULT = P3POptions()


def resolve(options: P3POptions | None) -> P3POptions:
    """``options``, or the defaults for ``None``; ``ValueError`` for anything else."""
    if options is None:
        return DEFAULT
    if not isinstance(options, P3POptions):
        raise ValueError(f"options: expected a P3POptions or None, not {type(options).__name__}")
    return options
