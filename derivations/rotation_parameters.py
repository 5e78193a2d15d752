"""The rotation parameters a, b, c from known scale factors (eqs. 13–15).

With the λ_i known, the difference equations of eq. 6 (:func:`collinearity.difference_equations`,
derived from eq. 1) are linear in s = (a, b, c): nine observation equations l = A s (eq. 13),
normal matrix N = AᵀA (eq. 14) and normal vector n = Aᵀl (eq. 15). Everything here is computed
from the derived eq. 6 and compared with the transcription in :mod:`derivations.printed`.

Structure (proved in :func:`structure_identities`). For a pair (i, j) of eq. 7 write

* d_ij = (X_ij, Y_ij, Z_ij) — object difference,
* u_ij = λ_i v_i − λ_j v_j with v_i = (x_i, y_i, −z) — scaled image difference,
* w_ij = d_ij + u_ij.

Then the three rows of pair (i, j) are l = d − u and A = −[w]_×, so
N = Σ (|w|² I − w wᵀ) and n = 2 Σ u × d (the factor 2 of eq. 15 is right). On the model
(eq. 1) d = R u, hence w = (I + R) u = 2 (I − S)⁻¹ u and l = A s exactly: the nine equations are
consistent and the least-squares solution is the exact one.

Findings: printed eq. 13 is derived eq. 13 with z → −z (image vector (x, y, +z)); printed 14
and 15 are exactly AᵀA and Aᵀl of printed 13, so they inherit the sign error (entries with z).
On exact three-point data the printed system is still consistent (zero residual) but its
solution is the wrong rotation R' = R H diag(1, 1, −1) (:func:`mirror_rotation`).
"""

from __future__ import annotations

from functools import cache
from typing import Any

import numpy as np
import sympy as sp

from derivations import printed
from derivations import symbols as s
from derivations.cayley import rotation_matrix
from derivations.collinearity import collinearity, difference_equations
from derivations.configurations import Configuration, rational_configuration
from derivations.exact import is_zero
from derivations.verdicts import Verdict

#: Row names of eq. 13 in the paper's order (three per pair of eq. 7).
ROWS = ("f14", "f25", "f36", "f47", "f58", "f69", "f71", "f82", "f93")
#: Entry names of eq. 14 (upper triangle; the matrix is symmetric).
ENTRIES = ("a11", "a12", "a13", "a22", "a23", "a33")
#: Seed of the rational configuration used for the counterexamples.
COUNTEREXAMPLE_SEED = 1


def _unknowns() -> sp.Matrix:
    return sp.Matrix(s.CAYLEY)


# --- eq. 13 ------------------------------------------------------------------------------


@cache
def observation_equations() -> tuple[sp.Matrix, sp.Matrix]:
    """Eq. 13 derived: (l, A) with l = A (a, b, c)ᵀ on the model, rows f14, f25, f36, f47, ….

    Each derived difference equation f of eq. 6 is linear in (a, b, c): A is its Jacobian and
    l = −f(a = b = c = 0), so that f = A s − l. The paper's sign convention for l follows.
    """
    diffs = difference_equations()
    rows = [f for pair in s.PAIRS for f in diffs[pair]]
    zero = dict.fromkeys(s.CAYLEY, 0)
    A = sp.Matrix([[sp.expand(sp.diff(f, p)) for p in s.CAYLEY] for f in rows])
    lhs = sp.Matrix([sp.expand(-f.xreplace(zero)) for f in rows])
    # f must be exactly affine in (a, b, c), otherwise eq. 13 would not be a linear system.
    rest = sp.Matrix(rows) - (A * _unknowns() - lhs)
    if not is_zero(rest):
        raise RuntimeError("eq. 6 is not affine in (a, b, c)")
    return lhs, A


@cache
def normal_matrix() -> sp.Matrix:
    """Eq. 14 derived: N = AᵀA of the derived eq. 13 (expanded polynomials)."""
    _, A = observation_equations()
    return (A.T * A).applyfunc(sp.expand)


@cache
def normal_vector() -> sp.Matrix:
    """Eq. 15 derived: n = Aᵀ l of the derived eq. 13 (expanded polynomials)."""
    lhs, A = observation_equations()
    return (A.T * lhs).applyfunc(sp.expand)


def pair_vectors(pair: tuple[int, int]) -> tuple[sp.Matrix, sp.Matrix, sp.Matrix]:
    """(d_ij, u_ij, w_ij) of pair (i, j): object difference, λ-scaled image difference, sum."""
    i, j = pair
    d = sp.Matrix([s.Xd[pair], s.Yd[pair], s.Zd[pair]])
    u = s.lam[i] * s.image_vector(i) - s.lam[j] * s.image_vector(j)
    return d, u, d + u


def _cross_matrix(w: sp.Matrix) -> sp.Matrix:
    """[w]_× with [w]_× q = w × q; S of eq. 3 is [(a, b, c)]_×."""
    return s.skew(*w)


@cache
def structure_identities() -> dict[str, bool]:
    """Identities proved by expansion to zero (polynomial identities in all data symbols).

    * ``rows``: the rows of pair (i, j) are l = d − u and A = −[w]_×;
    * ``normal_matrix``: N = Σ (|w|² I − w wᵀ) = tr(W) I − W with W = Σ w wᵀ;
    * ``normal_vector``: n = 2 Σ u × d;
    * ``cycle``: Σ u_ij = 0 and Σ d_ij = 0 (so the three w lie in a plane, rank W ≤ 2);
    * ``skew_is_cross``: S of eq. 3 is [(a, b, c)]_×, S q = (a, b, c) × q;
    * ``i_plus_r``: I + R = 2 (I − S)⁻¹ (rational identity in a, b, c).
    """
    lhs, A = observation_equations()
    rows_ok, n_sum, w_sum = True, sp.zeros(3, 1), sp.zeros(3, 3)
    u_sum, d_sum = sp.zeros(3, 1), sp.zeros(3, 1)
    for k, pair in enumerate(s.PAIRS):
        d, u, w = pair_vectors(pair)
        block = slice(3 * k, 3 * k + 3)
        rows_ok &= is_zero(lhs[block, 0] - (d - u)) and is_zero(A[block, :] + _cross_matrix(w))
        n_sum += 2 * u.cross(d)
        w_sum += w * w.T
        u_sum += u
        d_sum += d.subs(s.DIFFERENCES)
    q = sp.Matrix(sp.symbols("q1:4"))
    eye = sp.eye(3)
    return {
        "rows": rows_ok,
        "normal_matrix": is_zero(normal_matrix() - (w_sum.trace() * eye - w_sum)),
        "normal_vector": is_zero(normal_vector() - n_sum),
        "cycle": is_zero(u_sum) and is_zero(d_sum),
        "skew_is_cross": is_zero(s.skew() * q - _unknowns().cross(q)),
        "i_plus_r": is_zero(eye + rotation_matrix() - 2 * (eye - s.skew()).inv()),
    }


@cache
def model_substitution() -> dict[sp.Symbol, sp.Expr]:
    """X_ij of eq. 7 in terms of eq. 1: X_i − X_j = λ_i R v_i − λ_j R v_j (X_0 cancels)."""
    points = {}
    for i in s.INDICES:
        p = s.object_point(i) - collinearity(i)  # = X_0 + λ_i R v_i, solved from eq. 1
        points.update({s.X[i]: p[0], s.Y[i]: p[1], s.Z[i]: p[2]})
    return {k: sp.cancel(v.xreplace(points)) for k, v in s.DIFFERENCES.items()}


@cache
def consistent_on_model() -> bool:
    """l − A s ≡ 0 after substituting eq. 1 (cancel to zero): the 9 equations are consistent.

    Hence AᵀA s = Aᵀl has the true (a, b, c) as solution and, when N is regular, least squares
    returns it exactly (residual zero).
    """
    lhs, A = observation_equations()
    residual = (lhs - A * _unknowns()).xreplace(model_substitution())
    return is_zero(residual)


# --- the printed equations against the derived ones --------------------------------------


def printed_normal_matrix() -> sp.Matrix:
    """Eq. 14 as printed, assembled into a symmetric 3×3 matrix (a21 = a12 etc., as stated)."""
    e = printed.equation("14")
    return sp.Matrix(3, 3, lambda r, q: e[f"a{min(r, q) + 1}{max(r, q) + 1}"])


def _mismatches(printed_m: sp.Matrix, derived_m: sp.Matrix, names: list[str]) -> list[str]:
    diff = (printed_m - derived_m).applyfunc(sp.expand)
    return [name for name, e in zip(names, diff, strict=True) if e != 0]


def _mirror(m: sp.Matrix) -> sp.Matrix:
    """z → −z: the derived equations for the image vector (x, y, +z) instead of (x, y, −z)."""
    return m.subs(s.z, -s.z)


_A_NAMES = [f"{r}:{p}" for r in ROWS for p in ("a", "b", "c")]
_N_NAMES = [f"a{r}{q}" for r in (1, 2, 3) for q in (1, 2, 3)]
_n_NAMES = ["n1", "n2", "n3"]


@cache
def comparison() -> dict[str, Any]:
    """Element-by-element comparison of printed 13, 14, 15 with the derived forms.

    Keys: ``13_lhs``/``13_matrix``/``14``/``15`` → list of mismatching entries (row names of
    eq. 13 like ``"f36"``, matrix entries ``"f14:b"`` (row, unknown), ``"a13"``, ``"n1"``);
    ``13_is_mirror``: printed 13 equals derived 13 with z → −z exactly;
    ``14_is_printed_AtA``/``15_is_printed_Atl``: printed 14/15 equal AᵀA and Aᵀl of *printed* 13;
    ``14_is_mirror``/``15_is_mirror``: printed 14/15 equal derived 14/15 with z → −z.
    """
    lhs, A = observation_equations()
    p_lhs, p_A = printed.equation("13")
    p_N, p_n = printed_normal_matrix(), printed.equation("15")
    return {
        "13_lhs": _mismatches(p_lhs, lhs, list(ROWS)),
        "13_matrix": _mismatches(p_A, A, _A_NAMES),
        "14": sorted({n for n in _mismatches(p_N, normal_matrix(), _N_NAMES)}, key=_N_NAMES.index),
        "15": _mismatches(p_n, normal_vector(), _n_NAMES),
        "13_is_mirror": not _mismatches(p_lhs, _mirror(lhs), list(ROWS))
        and not _mismatches(p_A, _mirror(A), _A_NAMES),
        "14_is_printed_AtA": not _mismatches(p_N, p_A.T * p_A, _N_NAMES),
        "15_is_printed_Atl": not _mismatches(p_n, p_A.T * p_lhs, _n_NAMES),
        "14_is_mirror": not _mismatches(p_N, _mirror(normal_matrix()), _N_NAMES),
        "15_is_mirror": not _mismatches(p_n, _mirror(normal_vector()), _n_NAMES),
        "14_symmetric": normal_matrix() == normal_matrix().T,
    }


# --- exact solution on data ----------------------------------------------------------------


def data_substitution(config: Configuration) -> dict[sp.Symbol, sp.Rational]:
    """The observed data of a configuration: image, object points, z, λ — no a, b, c, X_0."""
    hidden = set(s.CAYLEY) | set(s.CENTRE)
    return {k: v for k, v in config.substitution().items() if k not in hidden}


def _solve_normal_equations(N: sp.Matrix, n: sp.Matrix) -> sp.Matrix:
    if N.rank() < 3:
        raise ValueError("config: the normal matrix is singular (collinear points?)")
    return N.LUsolve(n)


def solve_rotation_parameters(
    data: dict[sp.Symbol, sp.Rational], *, form: str = "derived"
) -> sp.Matrix:
    """(a, b, c) from the normal equations N s = n, exactly (rational data in, rationals out).

    ``form="derived"`` uses the derived eqs. 14–15; ``form="printed"`` the printed ones
    literally. ``data`` must give x_i, y_i, z, λ_i and X_ij (see :func:`data_substitution`).
    """
    if form == "derived":
        N, n = normal_matrix(), normal_vector()
    elif form == "printed":
        N, n = printed_normal_matrix(), printed.equation("15")
    else:
        raise ValueError(f"form: expected 'derived' or 'printed', got {form!r}")
    N, n = N.xreplace(data), n.xreplace(data)
    free = N.free_symbols | n.free_symbols
    if free:
        raise ValueError(f"data: missing values for {sorted(map(str, free))}")
    return _solve_normal_equations(N, n)


def observation_residual(
    data: dict[sp.Symbol, sp.Rational], abc: sp.Matrix, *, form: str
) -> sp.Matrix:
    """l − A s of eq. 13 (derived or printed) at the data and the parameters ``abc``."""
    lhs, A = observation_equations() if form == "derived" else printed.equation("13")
    return (lhs - A * sp.Matrix(abc)).xreplace(data)


def mirror_rotation(config: Configuration) -> sp.Matrix:
    """R H M: the rotation the printed eqs. 13–15 return on exact data (exact, rational).

    M = diag(1, 1, −1) flips the image vector to (x, y, +z); H = I − 2 n nᵀ/|n|² reflects in the
    plane of the u_ij (n = u_12 × u_23). Why: on the model printed 13 reads
    d − M u = S'(d + M u), i.e. d = R' M u; R' = R H M does it because H u = u, and it is a
    rotation (det = +1·−1·−1). So the printed system is consistent too, with the wrong answer.
    """
    data = data_substitution(config)
    u = [pair_vectors(p)[1].xreplace(data) for p in s.PAIRS]
    normal = u[0].cross(u[1])
    reflect = sp.eye(3) - 2 * normal * normal.T / normal.dot(normal)
    return config.rotation * reflect * sp.diag(1, 1, -1)


#: Facts about the printed eqs. 13–15 that their verdicts state (keys of :func:`comparison`).
CLAIMS = (
    "13_is_mirror",
    "14_is_printed_AtA",
    "15_is_printed_Atl",
    "14_is_mirror",
    "15_is_mirror",
    "14_symmetric",
)


@cache
def _printed_is_mirror(seed: int = COUNTEREXAMPLE_SEED) -> bool:
    """On exact data the printed eqs. 13–15 are consistent and solve to R H M
    (:func:`mirror_rotation`), as the verdict of eq. 13 says."""
    config = rational_configuration(seed)
    data = data_substitution(config)
    abc = solve_rotation_parameters(data, form="printed")
    consistent = is_zero(observation_residual(data, abc, form="printed"))
    r = rotation_matrix().xreplace(dict(zip(s.CAYLEY, abc, strict=True)))
    return consistent and is_zero(r - mirror_rotation(config))


# --- conditioning --------------------------------------------------------------------------


def normal_spectrum(w: np.ndarray) -> tuple[np.ndarray, float]:
    """Eigenvalues of N and its condition number from the three w_ij (rows of ``w``, 3×3).

    N = tr(W) I − W (:func:`structure_identities`) with W = Σ w wᵀ of rank ≤ 2 (Σ w = 0): if
    μ₁ ≥ μ₂ ≥ μ₃ = 0 are W's eigenvalues, N has μ₂, μ₁, μ₁ + μ₂, so κ(N) = (μ₁ + μ₂)/μ₂ = κ(A)².
    N is singular exactly when the w_ij are parallel (μ₂ = 0).
    """
    w = np.asarray(w, dtype=float)
    if w.shape != (3, 3) or not np.all(np.isfinite(w)):
        raise ValueError("w: expected a finite 3×3 array (one w_ij per row)")
    if np.abs(w.sum(axis=0)).max() > 1e-9 * np.abs(w).max():  # the formula needs Σ w = 0
        raise ValueError("w: the three w_ij must sum to zero (w_12 + w_23 + w_31 = 0)")
    mu = np.sort(np.linalg.eigvalsh(w.T @ w))[::-1]
    mu1, mu2 = mu[0], max(mu[1], 0.0)
    eig = np.array([mu2, mu1, mu1 + mu2])
    return eig, (np.inf if mu2 == 0 else float((mu1 + mu2) / mu2))


@cache
def rank_identities() -> dict[str, bool]:
    """Why and when N loses rank (expansion/cancel to zero; q is a free 3-vector).

    * ``quadratic_form``: qᵀ N q = Σ |w_ij × q|², so N ⪰ 0 and N q = 0 ⇔ q ∥ every w_ij;
      with Σ w_ij = 0 the w span at most a plane, and N is regular ⇔ the w_ij are not all
      parallel;
    * ``gram_i_minus_s``: (I − S)ᵀ(I − S) = (1 + a² + b² + c²) I − s sᵀ, so (I − S)⁻¹ has
      singular value 1 along s = (a, b, c) and 1/√(1 + |s|²) = cos(θ/2) across it
      (|s| = tan(θ/2)). With w = 2 (I − S)⁻¹ u (``i_plus_r`` of :func:`structure_identities`,
      d = R u on the model), the w are parallel ⇔ the u are ⇔ the object points are
      collinear; as θ → 180° the components of w across the axis shrink like cos(θ/2).
    """
    q = sp.Matrix(sp.symbols("q1:4"))
    total = sp.Integer(0)
    for pair in s.PAIRS:
        w = pair_vectors(pair)[2]
        cr = w.cross(q)
        total += cr.dot(cr)
    quad = is_zero((q.T * normal_matrix() * q)[0] - total)
    i_minus_s = sp.eye(3) - s.skew()
    vec = _unknowns()
    gram = i_minus_s.T * i_minus_s - ((1 + vec.dot(vec)) * sp.eye(3) - vec * vec.T)
    return {"quadratic_form": quad, "gram_i_minus_s": is_zero(gram)}


def collinear_configuration(seed: int) -> Configuration:
    """An exact configuration with collinear object points (N of rank 2).

    From ``rational_configuration(seed)``, point 3 is moved to the midpoint of points 1, 2
    along the bundle: λ₃ = (λ₁ + λ₂)/2, x₃ = (λ₁x₁ + λ₂x₂)/(λ₁ + λ₂) (same for y), so
    λ₃ v₃ = (λ₁ v₁ + λ₂ v₂)/2 and X₃ = (X₁ + X₂)/2 by eq. 1.
    """
    base = rational_configuration(seed)
    (l1, l2, _), (p1, p2, _) = base.scales, base.image
    l3 = (l1 + l2) / 2
    p3 = tuple((l1 * p1[k] + l2 * p2[k]) / (l1 + l2) for k in range(2))
    return Configuration(base.cayley, base.centre, (l1, l2, l3), (p1, p2, p3), base.camera_constant)


@cache
def _numeric(kind: str):
    """Float evaluators of the derived N and of the w_ij (lambdified once)."""
    args = [s.z, *(v for i in s.INDICES for v in (s.x[i], s.y[i], s.lam[i]))]
    args += [v for p in s.PAIRS for v in (s.Xd[p], s.Yd[p], s.Zd[p])]
    if kind == "N":
        expr = normal_matrix()
    elif kind == "w":
        expr = sp.Matrix([list(pair_vectors(p)[2]) for p in s.PAIRS])
    else:
        expr = rotation_matrix()
        args = list(s.CAYLEY)
    return args, sp.lambdify(args, expr, "numpy")


def synthetic_data(
    theta: float, axis: tuple[float, float, float] = (1.0, 0.0, 0.0), flatness: float = 1.0
) -> dict[sp.Symbol, float]:
    """Float data of a fixed camera bundle whose rotation is θ about ``axis`` (eq. 1).

    Three rays (z = 50) with λ ≈ 2 (points about 100 away); ``flatness`` ∈ (0, 1] moves point 3
    towards the midpoint of points 1, 2 (0 would make the object points collinear). R is the
    derived Cayley R with (a, b, c) = tan(θ/2) · axis/|axis| (eq. 2).
    """
    if not 0 <= theta < np.pi:
        raise ValueError("theta: expected 0 ≤ θ < π (Cayley cannot reach 180°)")
    axis_v = np.asarray(axis, dtype=float)
    if axis_v.shape != (3,) or not np.isfinite(axis_v).all() or np.linalg.norm(axis_v) == 0:
        raise ValueError("axis: expected a finite non-zero 3-vector")
    if not 0 <= flatness <= 1:
        raise ValueError("flatness: expected a number in [0, 1]")
    zc = 50.0
    lams = np.array([2.0, 2.2, 1.9])
    p = lams[:, None] * np.array([[-10.0, -6.0, -zc], [12.0, -4.0, -zc], [1.0, 11.0, -zc]])
    p[2] = (1 - flatness) * 0.5 * (p[0] + p[1]) + flatness * p[2]  # λ_3 v_3
    lams[2] = -p[2, 2] / zc
    abc = np.tan(theta / 2) * axis_v / np.linalg.norm(axis_v)
    R = np.array(_numeric("R")[1](*abc), dtype=float)
    data: dict[sp.Symbol, float] = {s.z: zc}
    for i in s.INDICES:
        data[s.lam[i]] = float(lams[i - 1])
        data[s.x[i]], data[s.y[i]] = (float(v) for v in p[i - 1, :2] / lams[i - 1])
    for i, j in s.PAIRS:
        d = R @ (p[i - 1] - p[j - 1])  # X_i − X_j by eq. 1
        data[s.Xd[(i, j)]], data[s.Yd[(i, j)]], data[s.Zd[(i, j)]] = (float(v) for v in d)
    return data


def bundle_plane_normal(flatness: float = 1.0) -> tuple[float, float, float]:
    """Unit normal (camera frame) of the plane through the λ_i v_i of :func:`synthetic_data`.

    A rotation axis along it keeps every u_ij ⊥ s, so w = 2(I − S)⁻¹u is only scaled by
    2cos(θ/2) and turned: κ(N) does not depend on θ (see :func:`rank_identities`).
    """
    data = synthetic_data(0.0, flatness=flatness)
    u = numeric_w(data) / 2  # θ = 0: R = I, w = 2u
    n = np.cross(u[0], u[1])
    return tuple(float(v) for v in n / np.linalg.norm(n))


def numeric_normal_matrix(data: dict[sp.Symbol, float]) -> np.ndarray:
    """The derived N (eq. 14) evaluated in floats."""
    args, f = _numeric("N")
    return np.array(f(*(data[a_] for a_ in args)), dtype=float)


def numeric_w(data: dict[sp.Symbol, float]) -> np.ndarray:
    """The three w_ij = d_ij + u_ij (rows) in floats."""
    args, f = _numeric("w")
    return np.array(f(*(data[a_] for a_ in args)), dtype=float)


def condition_number(
    theta: float, axis: tuple[float, float, float] = (1.0, 0.0, 0.0), flatness: float = 1.0
) -> float:
    """κ(N) = (μ₁ + μ₂)/μ₂ for :func:`synthetic_data` (2-norm condition number of AᵀA)."""
    return normal_spectrum(numeric_w(synthetic_data(theta, axis, flatness)))[1]


# --- verdicts ------------------------------------------------------------------------------


def _counterexample(equation: str, seed: int = COUNTEREXAMPLE_SEED) -> dict[str, Any]:
    """Printed form fails, corrected form holds, on ``rational_configuration(seed)``."""
    config = rational_configuration(seed)
    data = data_substitution(config)
    truth = sp.Matrix(config.cayley)
    out: dict[str, Any] = {"seed": seed, "cayley": config.cayley}
    if equation == "13":
        out["printed_residual"] = list(observation_residual(data, truth, form="printed"))
        out["corrected_residual"] = list(observation_residual(data, truth, form="derived"))
        return out
    N, n = normal_matrix().xreplace(data), normal_vector().xreplace(data)
    if equation == "14":
        p_N = printed_normal_matrix().xreplace(data)
        out["printed_entries"] = {k: p_N[int(k[1]) - 1, int(k[2]) - 1] for k in ENTRIES}
        out["corrected_entries"] = {k: N[int(k[1]) - 1, int(k[2]) - 1] for k in ENTRIES}
        # normal equations with the true (a, b, c): N s − n, printed N vs derived N
        out["printed_residual"] = list(p_N * truth - n)
    else:
        p_n = printed.equation("15").xreplace(data)
        out["printed_entries"] = list(p_n)
        out["corrected_entries"] = list(n)
        out["printed_residual"] = list(N * truth - p_n)
    out["corrected_residual"] = list(N * truth - n)
    return out


def counterexample_holds(cx: dict[str, Any]) -> bool:
    """Printed residual non-zero and corrected residual zero (the erratum criterion)."""
    return any(r != 0 for r in cx["printed_residual"]) and all(
        r == 0 for r in cx["corrected_residual"]
    )


def _generic_w() -> sp.Matrix:
    """Generic w for the summation form: w = d_ij + λ_i v_i − λ_j v_j with indices i, j."""
    xi, xj, yi, yj = sp.symbols("x_i x_j y_i y_j", real=True)
    li, lj = sp.symbols("lambda_i lambda_j", real=True)
    Xij, Yij, Zij = sp.symbols("X_{ij} Y_{ij} Z_{ij}", real=True)
    return (
        sp.Matrix([Xij, Yij, Zij]) + li * sp.Matrix([xi, yi, -s.z]) - lj * sp.Matrix([xj, yj, -s.z])
    )


def _instantiate(expr: sp.Expr, pair: tuple[int, int]) -> sp.Expr:
    i, j = pair
    names = {
        "x_i": s.x[i], "x_j": s.x[j], "y_i": s.y[i], "y_j": s.y[j],
        "lambda_i": s.lam[i], "lambda_j": s.lam[j],
        "X_{ij}": s.Xd[pair], "Y_{ij}": s.Yd[pair], "Z_{ij}": s.Zd[pair],
    }  # fmt: skip
    return expr.xreplace({sym: names[sym.name] for sym in expr.free_symbols if sym.name in names})


@cache
def corrected_summation_forms() -> tuple[dict[str, sp.Expr], sp.Matrix, bool]:
    """Per-pair summands of corrected eqs. 14 and 15 with generic i, j, and their proof.

    Summands: |w|² δ − w wᵀ (eq. 14) and u × d (eq. 15 is 2 Σ u × d) with
    u_z = −(λ_i − λ_j) z. The bool
    says that summing the summands over the pairs of eq. 7 reproduces the derived N and n.
    """
    w = _generic_w()
    d = sp.Matrix(sp.symbols("X_{ij} Y_{ij} Z_{ij}", real=True))
    u = w - d
    Nw = (w.dot(w) * sp.eye(3) - w * w.T).applyfunc(sp.factor_terms)
    # half of the eq.-15 summand, collected on d for reading (the printed factor 2 kept outside)
    n_w = u.cross(d).applyfunc(lambda e: sp.collect(sp.expand(e), list(d), sp.factor))
    entries = {k: Nw[int(k[1]) - 1, int(k[2]) - 1] for k in ENTRIES}
    N_sum = sum((Nw.applyfunc(lambda e, p=p: _instantiate(e, p)) for p in s.PAIRS), sp.zeros(3))
    n_sum = 2 * sum(
        (n_w.applyfunc(lambda e, p=p: _instantiate(e, p)) for p in s.PAIRS), sp.zeros(3, 1)
    )
    ok = is_zero(N_sum - normal_matrix()) and is_zero(n_sum - normal_vector())
    return entries, n_w, ok


def _sum_latex(e: sp.Expr) -> str:
    return r"\sum_{i=1}^{3} \left[" + sp.latex(e) + r"\right]"


def corrected_latex(equation: str) -> str:
    """LaTeX of the corrected eq. 13, 14 or 15 (j = mod(i, 3) + 1)."""
    if equation == "13":
        lhs, A = observation_equations()
        return (
            f"{sp.latex(sp.ImmutableMatrix(lhs))} = {sp.latex(sp.ImmutableMatrix(A))} "
            f"{sp.latex(sp.ImmutableMatrix(_unknowns()))}"
        )
    entries, n_w, _ = corrected_summation_forms()
    if equation == "14":
        return r" ;\quad ".join(f"a_{{{k[1:]}}} = {_sum_latex(v)}" for k, v in entries.items())
    if equation == "15":
        rows = r" \\ ".join(_sum_latex(e) for e in n_w)
        return r"2 \begin{bmatrix} " + rows + r" \end{bmatrix}"
    raise ValueError(f"equation: expected '13', '14' or '15', got {equation!r}")


@cache
def _verdicts() -> tuple[Verdict, ...]:
    cmp = comparison()
    ids = structure_identities()
    consistent = consistent_on_model()
    _, _, sums_ok = corrected_summation_forms()
    if not (all(ids.values()) and consistent and sums_ok):
        raise RuntimeError(f"derivation of eqs. 13–15 failed: {ids}, {consistent}, {sums_ok}")
    # what the "why" texts below state about the printed forms, checked, not assumed
    claims = {k: cmp[k] for k in CLAIMS} | {"printed_solves_to_mirror": _printed_is_mirror()}
    if not all(claims.values()):
        raise RuntimeError(f"eqs. 13–15: a stated fact does not hold: {claims}")
    out = []
    for eq in ("13", "14", "15"):
        cx = _counterexample(eq)
        if eq == "13":
            wrong = cmp["13_lhs"] + cmp["13_matrix"]
            ok = not wrong
            why = (
                f"sign of the (λ_i−λ_j)z terms: printed 13 is derived 13 with z → −z "
                f"(image vector (x, y, +z) instead of eq. 1's (x, y, −z)); wrong entries: "
                f"{', '.join(wrong)}; the X, Y rows of l and the third rows of A hold. "
                "Printed eq. 6 has the right sign, so the slip is in going from 6 to 13. "
                "On exact data printed 13 is still consistent but solves to the wrong rotation "
                "R·H·diag(1, 1, −1) (H: reflection in the plane of the λ_i v_i)."
            )
        elif eq == "14":
            ok = not cmp["14"]
            upper = [k for k in ENTRIES if k in cmp["14"]]
            why = (
                f"{', '.join(upper)} carry +(λ_i−λ_j)z where AᵀA of the derived eq. 13 has "
                f"w_z = Z_ij − (λ_i−λ_j)z (N = Σ(|w|²I − wwᵀ), w = d + u); "
                f"{', '.join(k for k in ENTRIES if k not in upper)} and the symmetry hold. "
                "Printed 14 is exactly AᵀA of printed 13 (consistent with it, not with eq. 1)."
            )
        else:
            ok = not cmp["15"]
            why = (
                f"{', '.join(cmp['15'])}: the (λ_i−λ_j)z·(X|Y)_ij terms have the wrong sign; "
                "derived n = Aᵀl = 2Σ u_ij × d_ij with u_z = −(λ_i−λ_j)z (factor 2 right, "
                "n3 holds). Printed 15 is exactly Aᵀl of printed 13."
            )
        proof = (
            "sympy: derived rows are the exact Jacobian of derived eq. 6; printed − derived "
            "expanded entry by entry; printed = derived(z→−z) and printed 14/15 = AᵀA, Aᵀl of "
            "printed 13 by expansion; structure N = Σ(|w|²I−wwᵀ), n = 2Σu×d by expansion; "
            "derived l − A s ≡ 0 after substituting eq. 1 (cancel), so the 9 equations are "
            "consistent and least squares is exact."
        )
        if ok:
            out.append(Verdict(eq, "holds", printed.latex(eq), None, "matches derivation", proof))
        else:
            if not counterexample_holds(cx):
                raise RuntimeError(f"eq. {eq}: counterexample does not discriminate")
            out.append(
                Verdict(eq, "erratum", printed.latex(eq), corrected_latex(eq), why, proof, cx)
            )
    return tuple(out)


def verdicts() -> list[Verdict]:
    """Verdicts for eqs. 13, 14, 15 (computed by sympy, cached)."""
    return list(_verdicts())
