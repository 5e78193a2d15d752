"""The projection centre (eq. 16) and the exact end-to-end run of eqs. 12 → 13–15 → 16.

Eq. 1 solved for the centre gives, for every point s, X_0 = X_s − λ_s R v_s (v_s = (x_s, y_s,
−z)): the printed eq. 16 with s a data point. The paper adds that s "refers to the centroid of
the data" and that in practice the three per-point results are averaged. The average is
X_0 = X̄ − R · mean(λ_i v_i) and is exact; the centroid reading X̄ − λ̄ R v̄ (centroids of object
and image points, mean λ) is not: it is X_0 + (1/3) R Σ (λ_i − λ̄)(v_i − v̄), exact only
when Σ (λ_i − λ̄)(x_i − x̄) = Σ (λ_i − λ̄)(y_i − ȳ) = 0 (e.g. equal λ). The exact centroid
form uses the λ-weighted image centroid x̃ = Σ λ_i x_i / Σ λ_i: X_0 = X̄ − λ̄ R (x̃, ỹ, −z).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache
from typing import Any

import sympy as sp

from derivations import cayley, printed, scale_factors
from derivations import rotation_parameters as rp
from derivations import symbols as s
from derivations.cayley import rotation_matrix
from derivations.collinearity import collinearity
from derivations.configurations import Configuration, rational_configuration
from derivations.exact import is_zero
from derivations.verdicts import Verdict

COUNTEREXAMPLE_SEED = rp.COUNTEREXAMPLE_SEED


def _third(e: sp.Expr) -> sp.Expr:
    return e / 3


@cache
def centre_from_point(i: int) -> sp.Matrix:
    """X_0 from point i alone: eq. 1 (:func:`collinearity.collinearity`) solved for X_0."""
    if i not in s.INDICES:
        raise ValueError(f"i: expected 1, 2 or 3, got {i!r}")
    (sol,) = sp.linsolve(list(collinearity(i)), list(s.CENTRE))
    return sp.Matrix(sol).applyfunc(sp.cancel)


@cache
def centre_average() -> sp.Matrix:
    """The paper's practice: the mean of the three per-point centres."""
    return sum((centre_from_point(i) for i in s.INDICES), sp.zeros(3, 1)).applyfunc(_third)


def _mean(values: list[sp.Expr]) -> sp.Expr:
    return sp.Add(*values) / len(values)


@cache
def centroid_reading() -> sp.Matrix:
    """The text's reading of eq. 16: s = centroid — X̄ − λ̄ R (x̄, ȳ, −z) (plain centroids)."""
    centroid = {
        "X": _mean([s.X[i] for i in s.INDICES]),
        "Y": _mean([s.Y[i] for i in s.INDICES]),
        "Z": _mean([s.Z[i] for i in s.INDICES]),
        "x": _mean([s.x[i] for i in s.INDICES]),
        "y": _mean([s.y[i] for i in s.INDICES]),
        "lam": _mean([s.lam[i] for i in s.INDICES]),
    }
    return printed_centre(centroid, rotation=rotation_matrix())


@cache
def weighted_centroid_form() -> sp.Matrix:
    """Exact centroid form: X̄ − λ̄ R (x̃, ỹ, −z) with the λ-weighted image centroid x̃, ỹ."""
    total = sp.Add(*[s.lam[i] for i in s.INDICES])
    centroid = {
        "X": _mean([s.X[i] for i in s.INDICES]),
        "Y": _mean([s.Y[i] for i in s.INDICES]),
        "Z": _mean([s.Z[i] for i in s.INDICES]),
        "x": sp.Add(*[s.lam[i] * s.x[i] for i in s.INDICES]) / total,
        "y": sp.Add(*[s.lam[i] * s.y[i] for i in s.INDICES]) / total,
        "lam": total / 3,
    }
    return printed_centre(centroid, rotation=rotation_matrix())


def printed_centre(values: dict[str, sp.Expr], rotation: sp.Matrix | None = None) -> sp.Matrix:
    """Right-hand side of printed eq. 16 with X_s, Y_s, Z_s, x_s, y_s, λ_s replaced by ``values``.

    ``values`` has keys X, Y, Z, x, y, lam (as :data:`printed.S_INDEX`); ``rotation`` replaces
    the printed matrix (default: keep the printed one).
    """
    e = printed.equation("16")
    missing = set(printed.S_INDEX) - set(values)
    if missing:
        raise ValueError(f"values: missing {sorted(missing)}")
    sub = {printed.S_INDEX[k]: sp.sympify(v) for k, v in values.items()}
    R = e.rotation if rotation is None else rotation
    return (e.point - e.scale * R * e.image).xreplace(sub)


def _point_values(i: int) -> dict[str, sp.Expr]:
    return {"X": s.X[i], "Y": s.Y[i], "Z": s.Z[i], "x": s.x[i], "y": s.y[i], "lam": s.lam[i]}


@cache
def model_points() -> dict[sp.Symbol, sp.Expr]:
    """X_i, Y_i, Z_i from eq. 1: X_0 + λ_i R v_i."""
    out = {}
    for i in s.INDICES:
        p = s.object_point(i) - collinearity(i)
        out.update({s.X[i]: p[0], s.Y[i]: p[1], s.Z[i]: p[2]})
    return out


@cache
def centroid_defect() -> sp.Matrix:
    """(1/3) R Σ (λ_i − λ̄)(v_i − v̄): what the plain-centroid reading adds to X_0 (derived)."""
    lam_bar = _mean([s.lam[i] for i in s.INDICES])
    v_bar = sp.Matrix(
        [_mean([s.x[i] for i in s.INDICES]), _mean([s.y[i] for i in s.INDICES]), -s.z]
    )
    acc = sum(
        ((s.lam[i] - lam_bar) * (s.image_vector(i) - v_bar) for i in s.INDICES), sp.zeros(3, 1)
    )
    return rotation_matrix() * acc / 3


@cache
def proofs() -> dict[str, bool]:
    """Identities proved by sympy (cancel to zero after substituting eq. 1 for X_i).

    * ``per_point``: centre_from_point(i) = X_0 for i = 1, 2, 3;
    * ``printed_per_point``: printed eq. 16 with s = i, its own printed matrix, equals
      centre_from_point(i) (rational identity — includes the matrix part);
    * ``matrix``: printed matrix = derived R (:func:`cayley.compare_with_printed_eq16`);
    * ``average``: the mean of the three per-point centres is X_0;
    * ``weighted_centroid``: X̄ − λ̄ R (x̃, ỹ, −z) = X_0 with λ-weighted x̃, ỹ;
    * ``centroid_defect``: X̄ − λ̄ R v̄ − X_0 = (1/3) R Σ(λ_i − λ̄)(v_i − v̄) identically.
    """
    X0 = s.centre()
    on_model = model_points()
    per_point = all(is_zero((centre_from_point(i) - X0).xreplace(on_model)) for i in s.INDICES)
    printed_pp = all(
        is_zero(printed_centre(_point_values(i)) - centre_from_point(i)) for i in s.INDICES
    )
    defect = (centroid_reading() - X0 - centroid_defect()).xreplace(on_model)
    return {
        "per_point": per_point,
        "printed_per_point": printed_pp,
        "matrix": cayley.compare_with_printed_eq16().agree,
        "average": is_zero((centre_average() - X0).xreplace(on_model)),
        "weighted_centroid": is_zero((weighted_centroid_form() - X0).xreplace(on_model)),
        "centroid_defect": is_zero(defect),
    }


# --- the exact end-to-end run --------------------------------------------------------------


@dataclass(frozen=True)
class Resection:
    """Result of one exact run of eqs. 13–16 on a configuration (all exact rationals).

    ``centres[k]`` is eq. 16 with s = k + 1; ``centre`` their mean (the paper's practice);
    ``centroid_centre`` eq. 16 with the plain centroids (the text's reading of s);
    ``eq12_residuals`` the derived eq. 12 at the λ used; ``observation_residual`` l − A s of
    the eq. 13 used, at the solution.
    """

    form: str
    scales: tuple[sp.Rational, ...]
    eq12_residuals: tuple[sp.Rational, ...]
    cayley: tuple[sp.Rational, ...]
    observation_residual: tuple[sp.Rational, ...]
    centres: tuple[tuple[sp.Rational, ...], ...]
    centre: tuple[sp.Rational, ...]
    centroid_centre: tuple[sp.Rational, ...]


def _data_values(data: dict[sp.Symbol, sp.Rational], i: int) -> dict[str, sp.Rational]:
    return {k: v.xreplace(data) for k, v in _point_values(i).items()}


def _centroid_values(data: dict[sp.Symbol, sp.Rational]) -> dict[str, sp.Rational]:
    points = [_data_values(data, i) for i in s.INDICES]
    return {k: _mean([p[k] for p in points]) for k in points[0]}


def resect(config: Configuration, form: str = "derived") -> Resection:
    """Run eqs. 13–16 exactly on the data of ``config`` with its true λ (roots of eq. 12).

    ``form="derived"``: derived eqs. 14–15, then X_0 = X_s − λ_s R v_s per point (eq. 16 with the
    derived R). ``form="printed"``: printed 14/15 literally, then printed 16 (its own matrix)
    per point and with the centroid reading. The λ are checked against the derived eq. 12
    (:func:`scale_factors.scale_factor_system`); eq. 12 itself is solved elsewhere.
    """
    if not isinstance(config, Configuration):
        raise ValueError(f"config: expected a Configuration, got {type(config).__name__}")
    if form not in ("derived", "printed"):
        raise ValueError(f"form: expected 'derived' or 'printed', got {form!r}")
    data = rp.data_substitution(config)
    eq12 = tuple(e.xreplace(data) for e in scale_factors.scale_factor_system())
    abc = rp.solve_rotation_parameters(data, form=form)
    residual = tuple(rp.observation_residual(data, abc, form=form))
    cayley_sub = dict(zip(s.CAYLEY, abc, strict=True))
    R = None if form == "printed" else rotation_matrix().xreplace(cayley_sub)

    def centre_of(values: dict[str, sp.Rational]) -> tuple[sp.Rational, ...]:
        m = printed_centre(values, rotation=R).xreplace({**data, **cayley_sub})
        return tuple(m)

    centres = tuple(centre_of(_data_values(data, i)) for i in s.INDICES)
    mean = tuple(_mean(list(col)) for col in zip(*centres, strict=True))
    return Resection(
        form=form,
        scales=config.scales,
        eq12_residuals=eq12,
        cayley=tuple(abc),
        observation_residual=residual,
        centres=centres,
        centre=mean,
        centroid_centre=centre_of(_centroid_values(data)),
    )


def mirror_centre(config: Configuration) -> tuple[sp.Rational, ...]:
    """X_0 reflected in the plane of the three object points (exact)."""
    P = [sp.Matrix(p) for p in config.objects]
    normal = (P[1] - P[0]).cross(P[2] - P[0])
    X0 = sp.Matrix(config.centre)
    return tuple(X0 - 2 * normal * normal.dot(X0 - P[0]) / normal.dot(normal))


# --- verdict -------------------------------------------------------------------------------


def centroid_counterexample(seed: int = COUNTEREXAMPLE_SEED) -> dict[str, Any]:
    """On ``rational_configuration(seed)``: the plain-centroid reading misses X_0; the mean of
    the per-point centres and the λ-weighted centroid form hit it exactly."""
    config = rational_configuration(seed)
    sub = config.substitution()
    return {
        "seed": seed,
        "centre": config.centre,
        "centroid_reading": tuple(centroid_reading().xreplace(sub)),
        "average": tuple(centre_average().xreplace(sub)),
        "weighted_centroid": tuple(weighted_centroid_form().xreplace(sub)),
    }


@cache
def _verdicts() -> tuple[Verdict, ...]:
    p = proofs()
    if not all(p.values()):
        raise RuntimeError(f"derivation of eq. 16 failed: {p}")
    cx = centroid_counterexample()
    if (
        cx["centroid_reading"] == cx["centre"]
        or cx["average"] != cx["centre"]
        or cx["weighted_centroid"] != cx["centre"]
    ):
        raise RuntimeError("eq. 16: centroid counterexample does not discriminate")
    why = (
        "holds for s = each data point (eq. 1 solved for X_0; printed matrix = derived Cayley R), "
        "so the average of the three per-point results is exact. The text's claim that s may be "
        "the centroid is false: X̄ − λ̄R(x̄, ȳ, −z) = X_0 + (1/3)RΣ(λ_i−λ̄)(v_i−v̄) "
        f"(seed {cx['seed']}: off by a non-zero rational vector); exact with the λ-weighted image "
        "centroid x̃ = Σλ_i x_i/Σλ_i, i.e. X̄ − R·mean(λ_i v_i)."
    )
    proof = (
        "sympy: per-point centre from linsolve of eq. 1; printed 16 (s = i) − derived cancels to "
        "0; matrix via cayley.compare_with_printed_eq16; average, weighted-centroid form and the "
        "centroid defect identity cancel to 0 after substituting eq. 1 for X_i."
    )
    return (Verdict("16", "holds", printed.latex("16"), None, why, proof),)


def verdicts() -> list[Verdict]:
    """Verdict for eq. 16 (computed by sympy, cached)."""
    return list(_verdicts())
