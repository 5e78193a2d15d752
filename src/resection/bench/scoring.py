"""Accuracy of a solver's answers against the ground truth of :class:`Problems`.

A problem's ground truth is *found* when a returned pose is within ``ROTATION_TOLERANCE`` rad
and ``CENTRE_TOLERANCE`` (relative to the object distance) of it; a returned pose is
*spurious* when it is not the ground truth and does not reproduce the three image rays within
``RAY_TOLERANCE`` rad.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from resection.bench.problems import Array, Problems

ROTATION_TOLERANCE = 1e-6
CENTRE_TOLERANCE = 1e-6
RAY_TOLERANCE = 1e-6


def rotation_error(r: Array, r_ref: Array) -> Array:
    """Angle (rad) of r_refᵀ r, accurate for small errors (2 asin(|R − R_ref|_F / √8))."""
    fro = np.linalg.norm(np.asarray(r) - np.asarray(r_ref), axis=(-1, -2))
    return 2.0 * np.arcsin(np.minimum(fro / np.sqrt(8.0), 1.0))


def centre_error(c: Array, c_ref: Array, objects: Array) -> Array:
    """|X0 − X0_ref| relative to the distance from X0_ref to the object points' centroid."""
    ref = np.asarray(c_ref)
    scale = np.linalg.norm(ref - objects.mean(axis=-2), axis=-1)
    return np.linalg.norm(np.asarray(c) - ref, axis=-1) / scale


@dataclass(frozen=True)
class Solutions:
    """Up to ``slots`` solutions per problem: rotation (N, S, 3, 3), centre (N, S, 3), valid."""

    rotation: Array
    centre: Array
    valid: NDArray[np.bool_]

    def lists(self) -> list[list[tuple[Array, Array]]]:
        """Per problem, the valid (rotation, centre) pairs."""
        return [
            [(self.rotation[i, j], self.centre[i, j]) for j in np.nonzero(self.valid[i])[0]]
            for i in range(self.valid.shape[0])
        ]


def ray_errors(sol: Solutions, prob: Problems) -> Array:
    """(N, S): largest angle between the problem's image rays and those of each solution."""
    n = len(prob)
    v = np.concatenate([prob.image, -prob.camera_constant[:, None, None] * np.ones((n, 3, 1))], -1)
    d = np.einsum("nsij,nski->nskj", sol.rotation, prob.objects[:, None] - sol.centre[:, :, None])
    cos = np.sum(v[:, None] * d, -1) / (
        np.linalg.norm(v, axis=-1)[:, None] * np.maximum(np.linalg.norm(d, axis=-1), 1e-300)
    )
    return np.max(np.arccos(np.clip(cos, -1.0, 1.0)), axis=-1)


def matches(sol: Solutions, prob: Problems) -> tuple[NDArray[np.bool_], Array]:
    """(good, er), both (N, S): which solutions match the ground truth (rotation error
    < ROTATION_TOLERANCE rad and centre error < CENTRE_TOLERANCE relative), and every
    solution's rotation error."""
    er = rotation_error(sol.rotation, prob.rotation[:, None])
    ec = centre_error(sol.centre, prob.centre[:, None], prob.objects[:, None])
    return sol.valid & (er < ROTATION_TOLERANCE) & (ec < CENTRE_TOLERANCE), er


def matched_errors(sol: Solutions, prob: Problems) -> Array:
    """(N,): rotation error of the solution that matches the ground truth (the smallest if
    several do), NaN where none does."""
    return _best_match(*matches(sol, prob))


def _best_match(good: NDArray[np.bool_], er: Array) -> Array:
    best = np.where(good, er, np.inf).min(axis=1)
    return np.where(np.isfinite(best), best, np.nan)


@dataclass
class Accuracy:
    """Accumulated accuracy figures (see :func:`score`)."""

    problems: int = 0
    found: int = 0
    solutions: int = 0
    spurious: int = 0
    # rotation errors of the matching solutions, one array per added chunk
    errors: list[Array] = field(default_factory=list)

    def add(self, sol: Solutions, prob: Problems) -> None:
        good, er = matches(sol, prob)
        best = _best_match(good, er)
        hit = np.isfinite(best)
        with np.errstate(invalid="ignore"):
            rays = ray_errors(sol, prob)
        bad = sol.valid & ~good & ~(rays <= RAY_TOLERANCE)
        self.problems += len(prob)
        self.found += int(hit.sum())
        self.solutions += int(sol.valid.sum())
        self.spurious += int(bad.sum())
        self.errors.append(best[hit])

    def summary(self) -> dict[str, float | int]:
        e = np.concatenate(self.errors) if self.errors else np.array([])
        return {
            "found": self.found / max(self.problems, 1),
            "missed": self.problems - self.found,
            "median": float(np.median(e)) if e.size else float("nan"),
            "p99": float(np.percentile(e, 99)) if e.size else float("nan"),
            "mean_solutions": self.solutions / max(self.problems, 1),
            "spurious": self.spurious,
        }


def score(prob: Problems, sol: Solutions) -> dict[str, float | int]:
    """Fraction of problems whose ground truth is found, median / 99th-percentile rotation error
    of the matching solution, mean number of solutions, spurious solutions."""
    acc = Accuracy()
    acc.add(sol, prob)
    return acc.summary()
