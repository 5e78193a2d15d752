"""Code generator: writes ``src/resection/_generated/`` from the derivation (issue 6).

Every formula the solver evaluates is taken from a derived sympy object, reduced by
common-subexpression elimination (``sympy.cse``, temporaries ``_tmpN``) and printed twice:

* ``src/resection/_generated/kernels.py`` — numpy, each input an array with a leading batch
  dimension (any shape that broadcasts), so one call evaluates a stage for N problems;
* ``src/resection/_generated/c/resection_p3p.{h,c}`` — C99, the same kernels (those the C
  driver calls) as ``static`` functions plus the driver ``resection_p3p`` (no allocation, no
  globals).

The stages (kernels), each citing where its expressions come from:

=========================  =================================================================
``scale_system``           Gram entries g_ij = v_i·v_j and squared distances d_ij of derived
                           eq. 12 (``scale_factors.scale_factor_system``), read off as the
                           coefficients of its λ monomials (checked to reproduce eq. 12)
``eliminant``              Grunert's quartic in v = λ3/λ1 (``elimination.grunert``; see
                           :data:`ELIMINANT` for the measured comparison with the canonical
                           eliminant in λ1²)
``back_substitution``      λ1 (from the route's link), λ2 = u(v) λ1, λ3 = v λ1
``scale_residual``         the residual of eq. 12 (convergence and validity)
``fallback_scale``         λ2 from λ1 by eq. 12 for (1, 2), where u(v) is singular
``newton_step``            J⁻¹F on eq. 12, J its λ-Jacobian (sympy ``jacobian``, adjugate)
``object_dual_basis``      B⁻¹ for B = [D1 D2 D1×D2] of two object sides of eq. 7
                           (``alignment.dual_basis``), once per problem
``alignment``              R = Σ_k m_k d_kᵀ from eq. 6 for known λ (``alignment.rotation``)
``mean_centre``            X0 = X̄ − R p̄, eq. 16 averaged (``alignment.centre``)
``normal_equations``       N = AᵀA, n = Aᵀl of eqs. 13–15 from
                           ``rotation_parameters.observation_equations`` (checked equal to
                           ``normal_matrix()``/``normal_vector()``) — numpy only
``cayley_parameters``      (a, b, c) = N⁻¹ n by the adjugate, and κ = 27 det N / (tr N)³
                           — numpy only
``pose``                   R(a, b, c) (``cayley.rotation_matrix``, eqs. 2–3) and eq. 16 per
                           point (checked equal to ``projection_centre.centre_from_point``)
                           — numpy only
=========================  =================================================================

The rotation route: the solver (C, and numpy by default) takes R from eq. 6 by aligning two
sides of the object triangle with those of the camera-frame triangle λ_i v_i
(:mod:`derivations.alignment`), not from the paper's eqs. 13–15. Measured in the C solver
(PoseLib protocol, 20,000 problems, same machine and harness): the Cayley route with its
half-turn re-solve and backward-error gate cost about 100 ns of the solver's 445 ns; the
alignment with its orthogonality test costs a 3×3 product per solution, has no singularity at
180° (so no re-solve), and its median rotation error is lower (5.6·10⁻¹⁶ against 8.6·10⁻¹⁶,
after one Newton–Schulz step makes R orthogonal to rounding). The Cayley route stays
generated (numpy only, ``resection.p3p.ROTATION = "cayley"``) and tested against the
alignment; on exact data its normal equations lose nothing to the residual, their condition
number is κ(A)², and κ(A) is bounded once the 180° remedy keeps the rotation angle ≤ 120°.

The generic numerics (quartic roots, the Newton loop on eq. 12, the orthogonality test and the
triad fallback, the 180° remedy of the Cayley route, validity checks) are hand-written: in
``src/resection/p3p.py`` and ``quartic.py`` for numpy, and in the C template :data:`C_DRIVER`
below for C (emitted verbatim into ``resection_p3p.c``). Kernels marked numpy only
(``Kernel.in_c`` false) are not emitted into C.

Output is byte-identical on every run: fixed kernel order, fixed input order, sympy's canonical
CSE order, no timestamps. ``generate(update=False)`` only compares.
"""

from __future__ import annotations

import subprocess
import sys
from dataclasses import dataclass
from functools import cache
from pathlib import Path

import sympy as sp
from sympy.printing.c import C99CodePrinter
from sympy.printing.pycode import PythonCodePrinter

from derivations import alignment
from derivations import symbols as s
from derivations.cayley import rotation_matrix as cayley_rotation_matrix
from derivations.exact import is_zero

ROOT = Path(__file__).resolve().parent.parent
GENERATED = ROOT / "src" / "resection" / "_generated"
GENERATOR = "derivations.codegen"

# ---------------------------------------------------------------------------------------------
# Clean, printable input symbols (the paper's symbols have LaTeX names such as X_{12}).
# ---------------------------------------------------------------------------------------------

I3 = (1, 2, 3)
PAIR_NAMES = tuple(f"{i}{j}" for i, j in s.PAIRS)

#: Gram entries of the image vectors of eq. 1: g_ii = v_i·v_i, g_ij = v_i·v_j.
GRAM = {k: sp.Symbol(f"g{k}") for k in ("11", "22", "33", "12", "23", "31")}
#: Squared object distances d_ij = X_ij² + Y_ij² + Z_ij² (right-hand sides of eq. 12).
DIST = {p: sp.Symbol(f"d{p}") for p in PAIR_NAMES}
#: Generic normal matrix / vector entries.
NM = {k: sp.Symbol(f"n{k}") for k in ("11", "12", "13", "22", "23", "33")}
NV = {k: sp.Symbol(f"m{k}") for k in ("1", "2", "3")}


def _clean(sym: sp.Symbol) -> str:
    return sym.name.replace("_", "").replace("{", "").replace("}", "").replace("lambda", "lam")


def _data_inputs() -> list[sp.Symbol]:
    """Image coordinates, camera constant and the object differences of eq. 7."""
    out: list[sp.Symbol] = []
    for i in I3:
        out += [s.x[i], s.y[i]]
    out.append(s.z)
    for p in s.PAIRS:
        out += [s.Xd[p], s.Yd[p], s.Zd[p]]
    return out


GRAM_INPUTS = [GRAM[k] for k in ("11", "22", "33", "12", "23", "31")] + [
    DIST[p] for p in PAIR_NAMES
]
LAMBDAS = [s.lam[i] for i in I3]


# ---------------------------------------------------------------------------------------------
# The derived expressions, stage by stage.
# ---------------------------------------------------------------------------------------------


@cache
def scale_system() -> tuple[dict[sp.Symbol, sp.Expr], tuple[sp.Expr, ...]]:
    """Eq. 12 (derived) read as Σ g·λλ − d: the coefficient map and the system in g, d, λ.

    Returns ``(values, system)``: ``values`` maps each Gram/distance symbol to its expression
    in the data (read off the derived eq. 12, checked consistent across the pairs that share
    it), ``system`` is eq. 12 rewritten in those symbols: g_ii λ_i² − 2 g_ij λ_i λ_j +
    g_jj λ_j² − d_ij.
    """
    from derivations.scale_factors import scale_factor_system

    values: dict[sp.Symbol, sp.Expr] = {}

    def put(sym: sp.Symbol, expr: sp.Expr) -> None:
        expr = sp.expand(expr)
        if sym in values and not is_zero(values[sym] - expr):
            raise RuntimeError(f"eq. 12: inconsistent coefficient for {sym}")
        values[sym] = expr

    system = []
    for (i, j), name, eq in zip(s.PAIRS, PAIR_NAMES, scale_factor_system(), strict=True):
        poly = sp.Poly(sp.expand(eq), s.lam[i], s.lam[j])
        ii, jj = f"{i}{i}", f"{j}{j}"
        ij = name if name in GRAM else f"{j}{i}"
        put(GRAM[ii], poly.coeff_monomial(s.lam[i] ** 2))
        put(GRAM[jj], poly.coeff_monomial(s.lam[j] ** 2))
        put(GRAM[ij], -poly.coeff_monomial(s.lam[i] * s.lam[j]) / 2)
        put(DIST[name], -poly.coeff_monomial(1))
        if set(poly.monoms()) - {(2, 0), (0, 2), (1, 1), (0, 0)}:
            raise RuntimeError(f"eq. 12 for {(i, j)} is not a homogeneous quadratic minus d")
        system.append(
            GRAM[ii] * s.lam[i] ** 2
            - 2 * GRAM[ij] * s.lam[i] * s.lam[j]
            + GRAM[jj] * s.lam[j] ** 2
            - DIST[name]
        )
    # the rewritten system must reproduce derived eq. 12 exactly
    for new, old in zip(system, scale_factor_system(), strict=True):
        if not is_zero(new.subs(values) - old):
            raise RuntimeError("eq. 12 rewrite does not reproduce the derived system")
    return values, tuple(system)


@dataclass(frozen=True)
class Elimination:
    """An eliminant quartic and its back-substitution root ↦ (λ1, λ2, λ3), in g, d, root."""

    coefficients: tuple[sp.Expr, ...]  # root⁴ … root⁰
    back_substitution: tuple[sp.Expr, sp.Expr, sp.Expr]
    source: str


def _elimination_names() -> dict[sp.Symbol, sp.Symbol]:
    """derivations.elimination's Gram and distance symbols ↦ this module's, after checking
    that its Gram system, renamed, is :func:`scale_system`'s rewrite of eq. 12."""
    from derivations.elimination import systems as es

    rename = {es.GRAM[k]: GRAM[f"{k[0]}{k[1]}"] for k in es.GRAM}
    rename |= {es.D[p]: DIST[f"{p[0]}{p[1]}"] for p in es.D}
    _, mine = scale_system()
    theirs = [e.xreplace(rename) for e in es.gram_system()]
    if not all(is_zero(a - b) for a, b in zip(mine, theirs, strict=True)):
        raise RuntimeError("derivations.elimination's Gram system differs from eq. 12 here")
    return rename


#: Root variable of the canonical eliminant of derivations.elimination: t = λ1².
T = sp.Symbol("t")

#: Which eliminant of :mod:`derivations.elimination` the solver is generated from:
#: ``"grunert"`` — Grunert's quartic in v = λ3/λ1 (:mod:`~derivations.elimination.grunert`);
#: ``"canonical"`` — the canonical eliminant, a quartic in λ1² (``eliminant_coefficients``,
#: ``back_substitution``). Both were generated and measured (numpy solver, PoseLib protocol,
#: 2·10⁵ problems, seed 5): Grunert 0 ground truths missed, eliminant 141 ops after CSE;
#: canonical 15 missed, 865 ops (its coefficients are larger and worse conditioned, and λ3
#: comes from a subresultant of high degree). Hence Grunert.
ELIMINANT = "grunert"


@cache
def _imported_elimination() -> Elimination:
    """The eliminant of :mod:`derivations.elimination.eliminant`, a quartic in t = λ1².

    ``eliminant_coefficients("gram")`` (in g_ij, D_ij) and ``back_substitution("gram")``
    (λ3 from λ1, then λ2 from λ1 and λ3), renamed to this module's symbols; their Gram
    system is checked equal to :func:`scale_system`'s rewrite of eq. 12. λ1 = √t (λ1 > 0).
    """
    from derivations.elimination import eliminant as el

    rename = _elimination_names()
    coeffs = tuple(c.xreplace(rename) for c in el.eliminant_coefficients("gram"))
    back = {k: v.xreplace(rename) for k, v in el.back_substitution("gram").items()}
    l1, l2, l3 = LAMBDAS
    lam1 = sp.sqrt(T)
    lam3 = back[l3].subs(l1, lam1)
    lam2 = back[l2].subs({l1: lam1, l3: lam3})
    return Elimination(coeffs, (lam1, lam2, lam3), "derivations.elimination.eliminant")


#: Grunert's ratio v = λ3/λ1 (derivations.elimination.grunert).
V = sp.Symbol("v")


@cache
def _grunert_elimination() -> Elimination:
    """Grunert's quartic G(v), v = λ3/λ1, of :func:`derivations.elimination.grunert.grunert`.

    Back-substitution from the same route: u = λ2/λ1 from ``u_of_v``, λ1 from its ``link``
    λ1² k31(v) = D31 (λ1 > 0), λ2 = u λ1, λ3 = v λ1.
    """
    from derivations.elimination import grunert as gr
    from derivations.elimination import systems as es

    rename = _elimination_names() | {gr.v: V}
    route = gr.grunert(es.gram_system(), es.LAMBDAS)
    coeffs = tuple(sp.expand(c.xreplace(rename)) for c in route.quartic.all_coeffs())
    l1 = LAMBDAS[0]
    link = sp.Poly(route.link.xreplace(rename), l1)  # λ1² k31(v) − D31
    if set(link.monoms()) != {(2,), (0,)}:
        raise RuntimeError("Grunert link is not λ1² k − D")
    lam1 = sp.sqrt(-link.coeff_monomial(1) / link.coeff_monomial(l1**2))
    u_of_v = route.u_of_v.xreplace(rename)
    return Elimination(coeffs, (lam1, u_of_v * lam1, V * lam1), "derivations.elimination.grunert")


def elimination() -> Elimination:
    """The eliminant used by the generator (see :data:`ELIMINANT`)."""
    if ELIMINANT == "canonical":
        return _imported_elimination()
    if ELIMINANT == "grunert":
        return _grunert_elimination()
    raise ValueError(f"ELIMINANT: expected 'grunert' or 'canonical', got {ELIMINANT!r}")


def _root_symbol() -> sp.Symbol:
    return T if ELIMINANT == "canonical" else V


def _root_name() -> str:
    return "t = lambda1^2" if ELIMINANT == "canonical" else "v = lambda3/lambda1"


@cache
def newton_step() -> tuple[tuple[sp.Expr, ...], tuple[sp.Expr, ...]]:
    """Residual F of eq. 12 (in g, d, λ) and the Newton step J⁻¹F, J = ∂F/∂λ.

    J⁻¹F = adj(J) F / det J is formed on placeholders for the entries of J and F, which are
    substituted afterwards (not expanded): row ij of J has only the two entries ∂F_ij/∂λ_i,
    ∂F_ij/∂λ_j, and CSE then shares them; the expanded polynomial costs about twice the
    operations. The two forms are checked equal at exact rational points.
    """
    _, system = scale_system()
    f = sp.Matrix(system)
    jac = f.jacobian(LAMBDAS)
    jp = sp.Matrix(3, 3, lambda r, c: sp.Symbol(f"_J{r}{c}") if jac[r, c] != 0 else 0)
    fp = sp.Matrix([sp.Symbol(f"_F{r}") for r in range(3)])
    step_p = jp.adjugate() * fp / jp.det()
    sub = {jp[r, c]: jac[r, c] for r in range(3) for c in range(3) if jac[r, c] != 0}
    sub.update({fp[r]: f[r] for r in range(3)})
    step = step_p.xreplace(sub)
    expanded = (jac.adjugate() * f) / jac.det()
    for seed in range(2):  # the substitution is exact algebra; confirm it on exact numbers
        point = {
            v: sp.Rational(3 + 2 * seed + k, 7 + k) for k, v in enumerate((*GRAM_INPUTS, *LAMBDAS))
        }
        if (step.xreplace(point) - expanded.xreplace(point)) != sp.zeros(3, 1):
            raise RuntimeError("structured Newton step differs from adj(J) F / det J")
    return tuple(system), tuple(step)


def fallback_index() -> int:
    """0-based index of the scale factor the back-substitution takes from a *linear* equation.

    That equation's coefficient can vanish at a root (Grunert's singularity), so the solver
    has a fallback for this factor (:func:`fallback_scale`): λ2 for Grunert's v-route, λ3 for
    the canonical λ1² eliminant.
    """
    return 1 if ELIMINANT == "grunert" else 2  # canonical: λ3 from a subresultant


@cache
def fallback_scale() -> tuple[sp.Expr, sp.Expr]:
    """The fallback factor λ_k (k = :func:`fallback_index` + 1) from λ1 by eq. 12.

    λ_k solves eq. 12 for the pair (1, k) — (1, 2) or (3, 1) — a quadratic A λ_k² + B λ_k + C,
    returned in vertex form (−B/(2A), (B² − 4AC)/(4A²)): λ_k = mid ± √rad2.
    """
    _, system = scale_system()
    k = fallback_index() + 1
    eq = system[0] if k == 2 else system[2]
    poly = sp.Poly(eq, s.lam[k])
    if poly.degree() != 2 or poly.free_symbols & {s.lam[j] for j in I3 if j not in (1, k)}:
        raise RuntimeError(f"eq. 12 for the pair with λ{k} is not a quadratic in λ{k} and λ1")
    a2, a1, a0 = poly.all_coeffs()
    return sp.cancel(-a1 / (2 * a2)), sp.cancel((a1**2 - 4 * a2 * a0) / (4 * a2**2))


@cache
def normal_equations() -> tuple[sp.Matrix, sp.Matrix]:
    """Normal matrix N = AᵀA and vector n = Aᵀl of eq. 13 (eqs. 14–15).

    (l, A) is :func:`derivations.rotation_parameters.observation_equations` (derived from eq. 6).
    The products are kept unexpanded (sums of products of the nine rows, eq. 14's own form)
    so that CSE shares the rows; they are checked to expand to
    :func:`~derivations.rotation_parameters.normal_matrix` and ``normal_vector`` exactly.
    """
    from derivations import rotation_parameters as rp

    lhs, A = rp.observation_equations()
    A = A.applyfunc(sp.factor)
    lhs = lhs.applyfunc(sp.factor)
    n_mat = A.T * A
    n_vec = A.T * lhs
    if not is_zero(n_mat - rp.normal_matrix()):
        raise RuntimeError("normal matrix differs from derivations.rotation_parameters")
    if not is_zero(n_vec - rp.normal_vector()):
        raise RuntimeError("normal vector differs from derivations.rotation_parameters")
    return n_mat, n_vec


@cache
def cayley_solve() -> tuple[sp.Expr, sp.Expr, sp.Expr, sp.Expr]:
    """(a, b, c) = N⁻¹ m for a symmetric N by the adjugate, and det N.

    Generic 3×3 linear algebra. det N relative to the cube of the data scale is the caller's
    conditioning indicator: N becomes singular at a rotation of 180° (the caller's remedy),
    where the adjugate solution is meaningless even when it is finite.
    """
    n = sp.Matrix(
        [
            [NM["11"], NM["12"], NM["13"]],
            [NM["12"], NM["22"], NM["23"]],
            [NM["13"], NM["23"], NM["33"]],
        ]
    )
    m = sp.Matrix([NV["1"], NV["2"], NV["3"]])
    det = sp.expand(n.det())
    sol = n.adjugate() * m
    return (*(sp.expand(e) / det for e in sol), det)


@cache
def projection_centre(i: int) -> sp.Matrix:
    """Eq. 16 for point i, X0 = X_i − λ_i R(a, b, c) v_i, in the form the kernel evaluates.

    :func:`derivations.projection_centre.centre_from_point` (eq. 1 solved for the centre) is a
    single rational function; written with the entries of R(a, b, c) it shares them with the
    rotation output (CSE). The two forms are checked equal (difference cancels to zero).
    """
    from derivations.projection_centre import centre_from_point

    form = s.object_point(i) - s.lam[i] * cayley_rotation_matrix() * s.image_vector(i)
    if not is_zero(form - centre_from_point(i)):
        raise RuntimeError(f"eq. 16 for point {i} differs from derivations.projection_centre")
    return form


# ---------------------------------------------------------------------------------------------
# Kernels.
# ---------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Kernel:
    name: str
    summary: str
    equations: str
    inputs: tuple[sp.Symbol, ...]
    outputs: tuple[tuple[str, sp.Expr], ...]
    #: Emitted into the C export too (False: numpy only, e.g. the Cayley route of eqs. 13-15)
    in_c: bool = True

    @property
    def input_names(self) -> list[str]:
        return [_clean(v) for v in self.inputs]

    @cache  # noqa: B019 — kernels are module-level singletons
    def cse(self) -> tuple[list[tuple[sp.Symbol, sp.Expr]], list[sp.Expr]]:
        rename = {v: sp.Symbol(_clean(v), real=True) for v in self.inputs}
        exprs = [sp.sympify(e).xreplace(rename) for _, e in self.outputs]
        # sympy's plain and "basic" CSE; keep whichever needs fewer operations (deterministic)
        best = None
        for opt in (None, "basic"):
            tmps = sp.numbered_symbols("_tmp")
            reps, reduced = sp.cse(exprs, symbols=tmps, optimizations=opt, order="canonical")
            ops = sum(sp.count_ops(e) for _, e in reps) + sum(sp.count_ops(e) for e in reduced)
            if best is None or ops < best[0]:
                best = (ops, reps, reduced)
        return best[1], best[2]

    @property
    def op_count(self) -> int:
        reps, reduced = self.cse()
        return int(sum(sp.count_ops(e) for _, e in reps) + sum(sp.count_ops(e) for e in reduced))


@cache
def kernels() -> tuple[Kernel, ...]:
    values, _ = scale_system()
    elim = elimination()
    system, step = newton_step()
    n, m = normal_equations()
    rot = cayley_rotation_matrix()
    if not (all(alignment.proof().values()) and alignment.model_check()):
        raise RuntimeError("derivations.alignment: its proof or its model check fails")
    dual, align_r = alignment.dual_basis(), alignment.rotation()
    data = tuple(_data_inputs())
    gd = tuple(GRAM_INPUTS)
    lam = tuple(LAMBDAS)
    pose_in = tuple(
        [*s.CAYLEY, *lam]
        + [v for i in I3 for v in (s.X[i], s.Y[i], s.Z[i])]
        + [v for i in I3 for v in (s.x[i], s.y[i])]
        + [s.z]
    )
    return (
        Kernel(
            "scale_system",
            "Gram entries g_ij = v_i·v_j and squared distances d_ij of eq. 12",
            "eq. 12 (derivations.scale_factors.scale_factor_system), eq. 7",
            data,
            tuple((_clean(k), values[k]) for k in gd),
        ),
        Kernel(
            "eliminant",
            "coefficients e4..e0 of the eliminant quartic in " + _root_name(),
            f"eq. 12 eliminated ({elim.source})",
            gd,
            tuple((f"e{4 - k}", c) for k, c in enumerate(elim.coefficients)),
        ),
        Kernel(
            "back_substitution",
            "lambda1, lambda2, lambda3 from a root " + _root_name() + " of the eliminant",
            f"eq. 12 ({elim.source})",
            (*gd, _root_symbol()),
            tuple((f"lam{i}", e) for i, e in zip(I3, elim.back_substitution, strict=True)),
        ),
        Kernel(
            "scale_residual",
            "residual F of eq. 12 (convergence and validity check)",
            "eq. 12 (derivations.scale_factors.scale_factor_system)",
            (*gd, *lam),
            tuple((f"f{p}", e) for p, e in zip(PAIR_NAMES, system, strict=True)),
        ),
        Kernel(
            "fallback_scale",
            f"lambda{fallback_index() + 1} = mid +- sqrt(rad2) from lambda1 by eq. 12 "
            f"for the pair {'(1, 2)' if fallback_index() == 1 else '(3, 1)'}",
            "eq. 12 (derivations.scale_factors.scale_factor_system), solved for "
            f"lambda{fallback_index() + 1}",
            (*gd, lam[0]),
            tuple(zip(("mid", "rad2"), fallback_scale(), strict=True)),
        ),
        Kernel(
            "newton_step",
            "Newton step J^-1 F on eq. 12, J = dF/dlambda",
            "eq. 12 and its Jacobian (sympy.Matrix.jacobian, adjugate)",
            (*gd, *lam),
            tuple((f"dlam{i}", e) for i, e in zip(I3, step, strict=True)),
        ),
        Kernel(
            "object_dual_basis",
            "rows q_k of B^-1, B = [D1 D2 D1xD2] of the object sides D1 = X12, D2 = X31",
            "eq. 6 aligned (derivations.alignment.dual_basis), once per problem",
            tuple(v for p in alignment.SIDES for v in (s.Xd[p], s.Yd[p], s.Zd[p])),
            tuple((f"q{r_ + 1}{c_ + 1}", dual[r_, c_]) for r_ in range(3) for c_ in range(3)),
        ),
        Kernel(
            "alignment",
            "R = sum_k q_k d_k^T row-major, d1 = p1 - p2, d2 = p3 - p1, d3 = d1 x d2",
            "eq. 6 aligned (derivations.alignment.rotation)",
            (*alignment.DUAL[0], *alignment.DUAL[1], *alignment.DUAL[2], *lam, *data[:7]),
            tuple((f"r{m_ + 1}{n_ + 1}", align_r[m_, n_]) for m_ in range(3) for n_ in range(3)),
        ),
        Kernel(
            "mean_centre",
            "X0 = mean(X) - R mean(lambda_i v_i) for a rotation R (row-major)",
            "eq. 16 averaged over the points (derivations.alignment.centre)",
            (*alignment.ROT, *alignment.MEAN, *lam, *data[:7]),
            tuple(zip(("X0", "Y0", "Z0"), alignment.centre(), strict=True)),
        ),
        Kernel(
            "point_centres",
            "X0_i = X_i - lambda_i R v_i for each point i, R row-major (eq. 16 per point)",
            "eq. 16 (derivations.alignment.point_centres), the triad's backward error",
            (*alignment.ROT, *lam, *data[:7], *(v for i in I3 for v in (s.X[i], s.Y[i], s.Z[i]))),
            tuple(
                (f"{name}_{i}", alignment.point_centres()[3 * (i - 1) + c])
                for i in I3
                for c, name in enumerate(("X0", "Y0", "Z0"))
            ),
        ),
        Kernel(
            "normal_equations",
            "normal matrix N = A^T A and vector m = A^T l of eqs. 13-15",
            "eqs. 13-15 (derivations.rotation_parameters.observation_equations)",
            (*data, *lam),
            tuple((f"n{k}", n[int(k[0]) - 1, int(k[1]) - 1]) for k in NM)
            + tuple((f"m{k}", m[int(k) - 1]) for k in NV),
            in_c=False,
        ),
        Kernel(
            "cayley_parameters",
            "(a, b, c) = N^-1 m, N symmetric, by the adjugate, and det N",
            "normal equations of eq. 13 (generic 3x3 solve)",
            (*NM.values(), *NV.values()),
            tuple(zip(("a", "b", "c", "det"), cayley_solve(), strict=True)),
            in_c=False,
        ),
        Kernel(
            "pose",
            "R(a, b, c) row-major and X0 = X_i - lambda_i R v_i for each point i (eq. 16)",
            "eqs. 2-3 (derivations.cayley.rotation_matrix), eq. 16 "
            "(derivations.projection_centre.centre_from_point)",
            pose_in,
            tuple((f"r{m_ + 1}{n_ + 1}", rot[m_, n_]) for m_ in range(3) for n_ in range(3))
            + tuple(
                (f"{name}_{i}", e)
                for i in I3
                for name, e in zip(("X0", "Y0", "Z0"), projection_centre(i), strict=True)
            ),
            in_c=False,
        ),
    )


# ---------------------------------------------------------------------------------------------
# Printers.
# ---------------------------------------------------------------------------------------------


def _int_pow(printer, expr: sp.Pow) -> str | None:
    """x**n for small integers n as repeated multiplication (faster and exact in numpy/C)."""
    base, exp = expr.as_base_exp()
    if exp.is_Integer and 1 <= abs(int(exp)) <= 8:
        b = printer.parenthesize(base, sp.printing.precedence.PRECEDENCE["Mul"] + 1)
        n = abs(int(exp))
        # parenthesised: the Mul printer may put this power after a "/" (x/(b*b), not x/b*b)
        prod = b if n == 1 else "(" + "*".join([b] * n) + ")"
        return prod if exp > 0 else f"1.0/{prod}"
    return None


class _PowPrinter:
    """Integer powers as products, square roots by name; any other power is refused."""

    SQRT = "sqrt"

    def _print_Pow(self, expr, rational=False):
        out = _int_pow(self, expr)
        if out is not None:
            return out
        if expr.exp == sp.S.Half:
            return f"{self.SQRT}({self._print(expr.base)})"
        if expr.exp == -sp.S.Half:
            return f"1.0/{self.SQRT}({self._print(expr.base)})"
        raise ValueError(f"unsupported power {expr}")


class _NumpyPrinter(_PowPrinter, PythonCodePrinter):
    SQRT = "np.sqrt"

    def _print_Rational(self, expr):
        return f"{float(expr.p)!r}/{float(expr.q)!r}" if expr.q != 1 else f"{float(expr.p)!r}"

    def _print_Integer(self, expr):
        return f"{float(expr)!r}"


class _CPrinter(_PowPrinter, C99CodePrinter):
    def _print_Integer(self, expr):
        return f"{float(expr)!r}"


def _header_lines(comment: str, c: bool = False) -> list[str]:
    cayley = "" if c else " 13-15 (normal equations, the numpy-only Cayley route),"
    return [
        f"{comment} GENERATED by `python -m derivations` ({GENERATOR}), sympy {sp.__version__}.",
        f"{comment} DO NOT EDIT: change the derivation or the generator and regenerate.",
        f"{comment} Sources: eqs. 1-3 (model), 6-7 (differences; eq. 6 aligned for the rotation),",
        f"{comment} 12 (scale factors),{cayley} 16 (projection centre) of Zavoti's paper.",
    ]


def numpy_function(k: Kernel, printer: _NumpyPrinter) -> list[str]:
    """The lines of one kernel as a numpy function (its CSE temporaries, then its outputs)."""
    reps, reduced = k.cse()
    names = ", ".join(n for n, _ in k.outputs)
    out = [f"def {k.name}({', '.join(k.input_names)}):", f'    """{k.summary}.', ""]
    out.append(f"    From {k.equations}.")
    out.append(f"    Returns ({names}); {k.op_count} ops after CSE.")
    out.append('    """')
    out += [f"    {sym} = {printer.doprint(e)}" for sym, e in reps]
    out += [f"    {n} = {printer.doprint(e)}" for (n, _), e in zip(k.outputs, reduced, strict=True)]
    out.append(f"    return ({names},)")
    return out


def numpy_source() -> str:
    p = _NumpyPrinter()
    out = ['"""Solver stages generated from the derivation, vectorised over a leading batch axis.']
    out.append("")
    out += [line.replace("# ", "", 1) for line in _header_lines("#")]
    out.append("")
    out.append("Each input is a float array (or scalar); all broadcast together; every output has")
    out.append("the broadcast shape. Op counts are sympy.count_ops after CSE.")
    out.append('"""')
    out.append("")
    out.append("import numpy as np")
    out.append("")
    names = []
    for k in kernels():
        names.append(k.name)
        out.append("")
        out += numpy_function(k, p)
        out.append("")
    out.insert(out.index("import numpy as np") + 1, "")
    out.insert(out.index("import numpy as np") + 2, f"__all__ = {sorted(names)!r}")
    out.insert(
        out.index("import numpy as np") + 3,
        "\n#: 0-based index of the scale factor with the fallback of `fallback_scale`."
        f"\nFALLBACK_INDEX = {fallback_index()}",
    )
    return _ruff_format("\n".join(out).rstrip() + "\n", GENERATED / "kernels.py")


def _ruff_format(text: str, path: Path) -> str:
    """The project's formatter (ruff, pinned in environment.txt) applied to generated Python."""
    out = subprocess.run(
        [sys.executable, "-m", "ruff", "format", "--stdin-filename", str(path), "-"],
        input=text,
        capture_output=True,
        text=True,
        cwd=ROOT,
        check=False,
    )
    if out.returncode != 0:
        raise RuntimeError(f"ruff format failed on generated {path.name}: {out.stderr}")
    return out.stdout


C_API = """\
/* Three-point space resection (P3P) after Zavoti, generated from the derivation.
 *
 * image[i] = (x_i - x0, y_i - y0): reduced image coordinates of point i (principal point
 *            already subtracted), photogrammetric axes (x right, y up);
 * object[i] = (X_i, Y_i, Z_i);   camera_constant = z > 0.
 * Model (eq. 1): object[i] = centre + lambda_i * R * (x_i, y_i, -z), R image -> object.
 * Writes every physically valid solution (all lambda_i > 0) into rotation[k] (row-major R)
 * and centre[k], k < return value, ordered by increasing lambda_1 (duplicates removed).
 * Returns the number of solutions (0-4); 0 also for invalid input (non-finite values,
 * z <= 0, degenerate configurations). No allocation, no global state, thread-safe.
 */
int resection_p3p(const double image[3][2], const double object[3][3], double camera_constant,
                  double rotation[4][3][3], double centre[4][3]);

/* resection_p3p, and with scales != NULL also the scale factors (lambda_1, lambda_2,
 * lambda_3) of eq. 1 of solution k in scales[k] (for the image vectors (x_i, y_i, -z)). */
int resection_p3p_scales(const double image[3][2], const double object[3][3],
                         double camera_constant, double rotation[4][3][3], double centre[4][3],
                         double scales[4][3]);
"""


def c_kernels() -> tuple[Kernel, ...]:
    """The kernels emitted into the C export (the numpy-only Cayley route left out)."""
    return tuple(k for k in kernels() if k.in_c)


def c_header() -> str:
    lines = ["/*"]
    lines += [" *" + line[1:] for line in _header_lines("*", c=True)]
    lines.append(" *")
    lines.append(" * Kernels (static in resection_p3p.c), sympy.count_ops after CSE:")
    for k in c_kernels():
        lines.append(f" *   {k.name:<20s} {k.op_count:5d} ops   {k.equations}")
    lines.append(" */")
    lines.append("#ifndef RESECTION_P3P_H")
    lines.append("#define RESECTION_P3P_H")
    lines.append("")
    lines.append("#ifdef __cplusplus")
    lines.append('extern "C" {')
    lines.append("#endif")
    lines.append("")
    lines.append(C_API.rstrip())
    lines.append("")
    lines.append("#ifdef __cplusplus")
    lines.append("}")
    lines.append("#endif")
    lines.append("")
    lines.append("#endif /* RESECTION_P3P_H */")
    return "\n".join(lines) + "\n"


def _c_kernel(k: Kernel) -> list[str]:
    p = _CPrinter()
    reps, reduced = k.cse()
    lines = [
        f"/* {k.summary}. From {k.equations}; {k.op_count} ops after CSE.",
        f" * in:  {', '.join(k.input_names)}",
        f" * out: {', '.join(n for n, _ in k.outputs)} */",
        f"static void {k.name}(const double in[{len(k.inputs)}], double out[{len(k.outputs)}])",
        "{",
    ]
    used = set().union(*(e.free_symbols for _, e in reps), *(e.free_symbols for e in reduced))
    used_names = {v.name for v in used}
    for idx, name in enumerate(k.input_names):
        if name in used_names:  # unused inputs are not unpacked (no -Wunused warnings)
            lines.append(f"    const double {name} = in[{idx}];")
    for sym, e in reps:
        lines.append(f"    const double {sym} = {p.doprint(e)};")
    for idx, e in enumerate(reduced):
        lines.append(f"    out[{idx}] = {p.doprint(e)};")
    lines.append("}")
    return lines


def c_source() -> str:
    lines = ["/*"]
    lines += [" *" + line[1:] for line in _header_lines("*", c=True)]
    lines.append(" *")
    lines.append(" * Kernels: generated from sympy expressions (CSE, _tmpN temporaries).")
    lines.append(" * Driver (after the kernels): hand-written C numerics from the template")
    lines.append(" * derivations.codegen.C_DRIVER, emitted verbatim.")
    lines.append(" */")
    lines.append('#include "resection_p3p.h"')
    lines.append("")
    lines.append("#include <math.h>")
    lines.append("#include <stddef.h>")
    lines.append("")
    for k in c_kernels():
        lines += _c_kernel(k)
        lines.append("")
    lines.append("/* 0-based index of the scale factor with the fallback of fallback_scale */")
    lines.append(f"#define RP3P_FALLBACK_INDEX {fallback_index()}")
    lines.append(C_DRIVER.rstrip())
    return "\n".join(lines) + "\n"


# Hand-written C numerics around the generated kernels (emitted verbatim, after the kernels).
# It mirrors src/resection/p3p.py and quartic.py step by step; see their docstrings.
C_DRIVER = r"""
/* ---- hand-written driver (template derivations.codegen.C_DRIVER) ------------------------ */

#define RP3P_NEWTON_STEPS 1
#define RP3P_EXTRA_NEWTON_STEPS 20
#define RP3P_CONVERGED_TOLERANCE 1e-13
#define RP3P_RESIDUAL_TOLERANCE 1e-8
#define RP3P_ACCEPT_STEP_TOLERANCE 1e-9
#define RP3P_ORTHOGONALITY_TOLERANCE 1e-12
#define RP3P_BACKWARD_LIMIT 1e-10
#define RP3P_MIN_SCALE_RATIO 1e-7
#define RP3P_TWIN 1e-4
#define RP3P_DUPLICATE_TOLERANCE 1e-9
#define RP3P_NEAR_REAL 1e-2
#define RP3P_STEP_TOLERANCE 1e-14

/* Largest real root of x^3 + b x^2 + c x + d (Cardano / trigonometric; not polished: the
 * Newton steps on eq. 12 that follow polish lambda, see resection/quartic.py). */
static double rp3p_cubic_largest_root(double b, double c, double d)
{
    /* (constant reciprocals: a division by 3 or 27 costs a true division in IEEE C) */
    const double p = c - b * b * (1.0 / 3.0);
    const double q = (b * b * (2.0 / 27.0) - c * (1.0 / 3.0)) * b + d;
    const double disc = 0.25 * q * q + p * p * p * (1.0 / 27.0);
    double x;
    if (disc > 0) {
        /* Cardano with one cube root: the larger-magnitude term, the other from their product */
        const double big = -0.5 * q - copysign(sqrt(disc), q);
        const double w = cbrt(big);
        x = w != 0 ? w - p / (3.0 * w) : 0.0;
    } else {
        const double rho = sqrt(p < 0 ? p * (-1.0 / 3.0) : 0.0);
        double ca = rho > 0 ? -0.5 * q / (rho * rho * rho) : 0.0;
        ca = ca > 1.0 ? 1.0 : (ca < -1.0 ? -1.0 : ca);
        x = 2.0 * rho * cos(acos(ca) * (1.0 / 3.0));
    }
    return x - b * (1.0 / 3.0);
}

/* Real roots and near-real candidates of e[0] u^4 + ... + e[4] (Ferrari). Not polished: the
 * Newton steps on eq. 12 that follow polish lambda, and with it u, at no extra cost. */
static int rp3p_quartic_roots(const double e[5], double roots[4])
{
    double b, c, d, ee, bb, p, q, r, m, s2, t, k[5], inv;
    int n = 0, sgn, i, flip;
    if (!isfinite(e[0]) || !isfinite(e[1]) || !isfinite(e[2]) || !isfinite(e[3]) ||
        !isfinite(e[4]))
        return 0;
    /* Ferrari loses the ordinary roots when one root is huge (e[0] ~ 0): then solve the
     * reversed polynomial, whose roots are 1/u, and invert */
    flip = fabs(e[4]) > fabs(e[0]);
    for (i = 0; i < 5; ++i) k[i] = e[i + flip * (4 - 2 * i)]; /* (no branch on flip) */
    if (!(k[0] != 0)) return 0;
    inv = 1.0 / k[0];
    b = k[1] * inv;
    c = k[2] * inv;
    d = k[3] * inv;
    ee = k[4] * inv;
    bb = b * b;
    p = c - 0.375 * bb;
    q = (0.125 * bb - 0.5 * c) * b + d;
    r = ((-0.01171875 * bb + 0.0625 * c) * b - 0.25 * d) * b + ee;
    m = rp3p_cubic_largest_root(p, 0.25 * p * p - r, -0.125 * q * q);
    if (!(m > 0)) m = 0.0;
    s2 = sqrt(2.0 * m);
    t = (m + 0.5 * p) * (m + 0.5 * p) - r;
    t = copysign(sqrt(t > 0 ? t : 0.0), q);
    for (sgn = -1; sgn <= 1; sgn += 2) {
        const double bq = sgn * s2;
        const double cq = 0.5 * p + m - sgn * t;
        const double disc = bq * bq - 4.0 * cq;
        const double sd = sqrt(fabs(disc));
        if (disc >= 0) {
            const double y1 = -0.5 * (bq + copysign(sd, bq));
            const double y2 = y1 != 0 ? cq / y1 : -0.5 * (bq - copysign(sd, bq));
            roots[n++] = y1 - 0.25 * b;
            roots[n++] = y2 - 0.25 * b;
        } else if (0.5 * sd <= RP3P_NEAR_REAL * (1.0 + fabs(0.5 * bq))) {
            /* near-real pair a +- ib: two close real roots merged by rounding lie near a +- b */
            roots[n++] = -0.5 * bq - 0.5 * sd - 0.25 * b;
            roots[n++] = -0.5 * bq + 0.5 * sd - 0.25 * b;
        }
    }
    if (flip)
        for (i = 0; i < n; ++i) roots[i] = 1.0 / roots[i];
    return n;
}

/* Largest relative residual |F_ij| / d_ij of eq. 12 at in = (g, d, lambda); w = 1 / d. */
static double rp3p_residual(const double in[12], const double w[3])
{
    double f[3], r0, r1, r2;
    scale_residual(in, f);
    r0 = fabs(f[0]) * w[0];
    r1 = fabs(f[1]) * w[1];
    r2 = fabs(f[2]) * w[2];
    return r0 > r1 ? (r0 > r2 ? r0 : r2) : (r1 > r2 ? r1 : r2);
}

/* The fallback factor lambda_k (k = RP3P_FALLBACK_INDEX) from lambda1 by eq. 12: of the two
 * roots, the positive one with the smaller residual replaces in[9 + k] if that residual is
 * below res; returns the residual kept. */
static double rp3p_better_fallback(double in[12], const double gd[9], const double w[3],
                                   double res)
{
    double qin[10], quad[2], root, keep = in[9 + RP3P_FALLBACK_INDEX];
    int i, sg;
    for (i = 0; i < 9; ++i) qin[i] = gd[i];
    qin[9] = in[9];
    fallback_scale(qin, quad);
    root = sqrt(quad[1] > 0 ? quad[1] : 0.0);
    for (sg = -1; sg <= 1; sg += 2) {
        double rb;
        in[9 + RP3P_FALLBACK_INDEX] = quad[0] + sg * root;
        rb = rp3p_residual(in, w);
        if (rb < res && in[9 + RP3P_FALLBACK_INDEX] > 0) { /* only a positive one is physical */
            res = rb;
            keep = in[9 + RP3P_FALLBACK_INDEX];
        }
    }
    in[9 + RP3P_FALLBACK_INDEX] = keep;
    return res;
}

/* Mean centre and the squared backward error max_i |X0_i - X0|^2 / |lambda_i v_i|^2 (rad^2),
 * see p3p.py; range[i] = |lambda_i v_i|^2. Squared: compared with squared tolerances. */
static double rp3p_backward(const double cen[9], const double range[3], double mean[3])
{
    double err = 0.0;
    int i, c;
    for (c = 0; c < 3; ++c) mean[c] = (cen[c] + cen[3 + c] + cen[6 + c]) * (1.0 / 3.0);
    for (i = 0; i < 3; ++i) {
        const double d0 = cen[3 * i] - mean[0], d1 = cen[3 * i + 1] - mean[1];
        const double d2 = cen[3 * i + 2] - mean[2];
        const double e = (d0 * d0 + d1 * d1 + d2 * d2) / range[i];
        if (!(e <= err)) err = e;
    }
    return err;
}

/* Orthonormal frame of a triangle: e1 along side 12, e2 along the height of point 3 over it
 * (Gram-Schmidt twice: orthogonal to rounding even for a sliver), e3 = e1 x e2. */
static void rp3p_frame(double p[3][3], double e[3][3])
{
    double n, t;
    int c, it;
    for (c = 0; c < 3; ++c) {
        e[0][c] = p[0][c] - p[1][c];
        e[1][c] = p[2][c] - p[0][c];
    }
    n = 1.0 / sqrt(e[0][0] * e[0][0] + e[0][1] * e[0][1] + e[0][2] * e[0][2]);
    for (c = 0; c < 3; ++c) e[0][c] *= n;
    for (it = 0; it < 2; ++it) {
        t = e[1][0] * e[0][0] + e[1][1] * e[0][1] + e[1][2] * e[0][2];
        for (c = 0; c < 3; ++c) e[1][c] -= t * e[0][c];
    }
    n = 1.0 / sqrt(e[1][0] * e[1][0] + e[1][1] * e[1][1] + e[1][2] * e[1][2]);
    for (c = 0; c < 3; ++c) e[1][c] *= n;
    e[2][0] = e[0][1] * e[1][2] - e[0][2] * e[1][1];
    e[2][1] = e[0][2] * e[1][0] - e[0][0] * e[1][2];
    e[2][2] = e[0][0] * e[1][1] - e[0][1] * e[1][0];
}

/* The per-point centres X0_i = X_i - lambda_i R v_i of eq. 16 for a rotation R (row-major). */
static void rp3p_centres(double obj[3][3], const double data[16], const double lam[3],
                         const double r[9], double cen[9])
{
    double in[28];
    int i, c;
    for (i = 0; i < 9; ++i) in[i] = r[i];
    for (i = 0; i < 3; ++i) in[9 + i] = lam[i];
    for (i = 0; i < 7; ++i) in[12 + i] = data[i];
    for (i = 0; i < 3; ++i)
        for (c = 0; c < 3; ++c) in[19 + 3 * i + c] = obj[i][c];
    point_centres(in, cen);
}

/* R and the per-point centres for known lambda from eq. 6 (X_i - X_j = R (lambda_i v_i -
 * lambda_j v_j)): R maps the frame of the camera-frame triangle onto that of the object
 * triangle (see _triad in resection/p3p.py). */
static void rp3p_triad(double obj[3][3], double big[3][3], const double data[16],
                       const double lam[3], double r[9], double cen[9])
{
    double p[3][3], small[3][3];
    int i, row, col;
    for (i = 0; i < 3; ++i) {
        p[i][0] = lam[i] * data[2 * i];
        p[i][1] = lam[i] * data[2 * i + 1];
        p[i][2] = -lam[i];
    }
    rp3p_frame(p, small);
    for (row = 0; row < 3; ++row)
        for (col = 0; col < 3; ++col)
            r[3 * row + col] = big[0][row] * small[0][col] + big[1][row] * small[1][col] +
                               big[2][row] * small[2][col];
    rp3p_centres(obj, data, lam, r, cen);
}

/* Orthogonality defect sum_{i<=j} |E_ij| of a row-major R, E = R R^T - I (NaN for a
 * non-finite R; a sum, not a max: no data-dependent branches), and one Newton-Schulz step
 * towards the nearest rotation, R <- R - E R / 2 (the defect becomes O(E^2), rounding; the
 * step moves R by O(E)). */
static double rp3p_orthonormalise(double r[9])
{
    double e[3][3], out[9];
    int i, c, k;
    for (i = 0; i < 3; ++i)
        for (c = i; c < 3; ++c)
            e[i][c] = e[c][i] = r[3 * i] * r[3 * c] + r[3 * i + 1] * r[3 * c + 1] +
                                r[3 * i + 2] * r[3 * c + 2] - (i == c ? 1.0 : 0.0);
    for (i = 0; i < 3; ++i)
        for (k = 0; k < 3; ++k)
            out[3 * i + k] = r[3 * i + k] - 0.5 * (e[i][0] * r[k] + e[i][1] * r[3 + k] +
                                                   e[i][2] * r[6 + k]);
    for (i = 0; i < 9; ++i) r[i] = out[i];
    return fabs(e[0][0]) + fabs(e[1][1]) + fabs(e[2][2]) + fabs(e[0][1]) + fabs(e[0][2]) +
           fabs(e[1][2]);
}

/* All n values finite: v * 0 is 0 for a finite v and NaN otherwise (branch-free). */
static int rp3p_finite(const double *v, int n)
{
    double z = 0.0;
    int i;
    for (i = 0; i < n; ++i) z += v[i] * 0.0;
    return z == 0.0;
}

/* Start for a second solution of eq. 12 near the solution lam (see _second_root in
 * resection/p3p.py): F(lam + t n) = t J n + t^2 Q(n) with Q the quadratic part (F at d = 0),
 * J from the residual kernel, n and u the null directions of J (largest cross product of two
 * rows / columns), t = -u.Jn / u.Q(n). Returns 0 where there is none. */
static int rp3p_second_root(const double gd[9], const double lam[3], double out[3])
{
    double in[12], q0[12], base[3], f[3], qv[3], jac[3][3], n[3], u[3], jn = 0.0, qn = 0.0, t;
    double h = fabs(lam[0]) + fabs(lam[1]) + fabs(lam[2]);
    int i, c, pass;
    for (i = 0; i < 9; ++i) in[i] = q0[i] = gd[i];
    q0[6] = q0[7] = q0[8] = 0.0; /* d = 0: the quadratic part */
    for (i = 0; i < 3; ++i) in[9 + i] = lam[i];
    scale_residual(in, base);
    for (c = 0; c < 3; ++c) {
        for (i = 0; i < 3; ++i) {
            in[9 + i] = lam[i] + (i == c ? h : 0.0);
            q0[9 + i] = i == c ? h : 0.0;
        }
        scale_residual(in, f);
        scale_residual(q0, qv);
        for (i = 0; i < 3; ++i) jac[i][c] = (f[i] - base[i] - qv[i]) / h;
    }
    for (pass = 0; pass < 2; ++pass) { /* pass 0: rows -> n; pass 1: columns -> u */
        double best = -1.0, *v = pass == 0 ? n : u;
        int a;
        for (a = 0; a < 3; ++a) {
            const int b = (a + 1) % 3;
            double r[2][3], x[3], size;
            for (i = 0; i < 3; ++i) {
                r[0][i] = pass == 0 ? jac[a][i] : jac[i][a];
                r[1][i] = pass == 0 ? jac[b][i] : jac[i][b];
            }
            x[0] = r[0][1] * r[1][2] - r[0][2] * r[1][1];
            x[1] = r[0][2] * r[1][0] - r[0][0] * r[1][2];
            x[2] = r[0][0] * r[1][1] - r[0][1] * r[1][0];
            size = sqrt(x[0] * x[0] + x[1] * x[1] + x[2] * x[2]);
            if (size > best) {
                best = size;
                for (i = 0; i < 3; ++i) v[i] = x[i];
            }
        }
        if (!(best > 0)) return 0;
        for (i = 0; i < 3; ++i) v[i] /= best;
    }
    for (i = 0; i < 3; ++i) q0[9 + i] = n[i];
    scale_residual(q0, qv);
    for (i = 0; i < 3; ++i) {
        jn += u[i] * (jac[i][0] * n[0] + jac[i][1] * n[1] + jac[i][2] * n[2]);
        qn += u[i] * qv[i];
    }
    t = -jn / qn;
    if (!isfinite(t) || t == 0) return 0;
    for (i = 0; i < 3; ++i) out[i] = lam[i] + t * n[i];
    return rp3p_finite(out, 3);
}

int resection_p3p(const double image[3][2], const double object[3][3], double camera_constant,
                  double rotation[4][3][3], double centre[4][3])
{
    return resection_p3p_scales(image, object, camera_constant, rotation, centre, NULL);
}

int resection_p3p_scales(const double image[3][2], const double object[3][3],
                         double camera_constant, double rotation[4][3][3], double centre[4][3],
                         double scales[4][3])
{
    double img[3][2], obj[3][3], centroid[3] = {0.0, 0.0, 0.0};
    double data[16], gd[9], w[3], e[5], roots[4], objframe[3][3], sol_size2[4];
    double sol_lam[4][3], extra[4][3], ain[19], cin[22];
    int second[4] = {0, 0, 0, 0}; /* extra[i] is a second-root start (see below) */
    double big = 0.0, inv, inv_z, scale, z = camera_constant;
    int i, j, c, nroots, nextra = 0, count = 0, twin[4], have_frame = 0;
    static const int pairs[3][2] = {{0, 1}, {1, 2}, {2, 0}};

    if (!(z > 0) || !isfinite(z)) return 0;
    for (i = 0; i < 3; ++i)
        if (!rp3p_finite(image[i], 2) || !rp3p_finite(object[i], 3)) return 0;
    for (i = 0; i < 3; ++i)
        for (c = 0; c < 3; ++c) centroid[c] += object[i][c] * (1.0 / 3.0);
    /* normalisation: image vectors (x/z, y/z, -1); objects centred, largest offset 1 (no
     * squares: none overflow at 1e200 or underflow at 1e-200) */
    for (i = 0; i < 3; ++i)
        for (c = 0; c < 3; ++c) {
            const double a = fabs(object[i][c] - centroid[c]);
            big = a > big ? a : big;
        }
    if (!(big > 0) || !isfinite(big)) return 0;
    scale = big;
    inv = 1.0 / scale; /* (one division; the products below are exact scalings up to rounding) */
    inv_z = 1.0 / z;
    for (i = 0; i < 3; ++i) {
        img[i][0] = image[i][0] * inv_z;
        img[i][1] = image[i][1] * inv_z;
        for (c = 0; c < 3; ++c) obj[i][c] = (object[i][c] - centroid[c]) * inv;
    }
    for (i = 0; i < 3; ++i) {
        data[2 * i] = img[i][0];
        data[2 * i + 1] = img[i][1];
    }
    data[6] = 1.0;
    for (i = 0; i < 3; ++i)
        for (c = 0; c < 3; ++c)
            data[7 + 3 * i + c] = obj[pairs[i][0]][c] - obj[pairs[i][1]][c]; /* eq. 7 */

    scale_system(data, gd);
    w[0] = 1.0 / gd[6];
    w[1] = 1.0 / gd[7];
    w[2] = 1.0 / gd[8];
    eliminant(gd, e);
    nroots = rp3p_quartic_roots(e, roots);
    /* near-double roots (two solutions sharing v, e.g. lambda1 = lambda3): the linear
     * back-substitution of the fallback factor is 0/0 there, treated as failed below */
    for (j = 0; j < nroots; ++j) {
        twin[j] = 0;
        for (i = 0; i < nroots; ++i)
            if (i != j && fabs(roots[i] - roots[j]) <= RP3P_TWIN * fabs(roots[j])) twin[j] = 1;
    }

    { /* the object side of the alignment (see below), once per problem: B^-1 of the sides
       * D1 = X12, D2 = X31 and the mean object point; then lambda is filled in per candidate */
        double sides[6];
        for (c = 0; c < 3; ++c) {
            sides[c] = data[7 + c];
            sides[3 + c] = data[13 + c];
            cin[9 + c] = (obj[0][c] + obj[1][c] + obj[2][c]) * (1.0 / 3.0);
        }
        object_dual_basis(sides, ain);
        for (i = 0; i < 7; ++i) ain[12 + i] = cin[15 + i] = data[i];
    }

    for (j = 0; j < nroots + nextra; ++j) {
        double in[12], lam[3], start[3], step[3], r[9], mean[3];
        double lam_out[3], size2, res;
        int it, conv = 0, accepted = 0, pos, dup = 0, near, settled;
        for (i = 0; i < 9; ++i) in[i] = gd[i];
        if (j >= nroots) { /* a second candidate from the fallback (see below) */
            for (i = 0; i < 3; ++i) lam[i] = extra[j - nroots][i];
        } else {
            const int other = 3 - RP3P_FALLBACK_INDEX; /* the factor given by the root */
            if (!(roots[j] > 0) || !isfinite(roots[j])) continue; /* (1/0 of the flip: inf) */
            in[9] = roots[j];
            back_substitution(in, lam);
            if (!isfinite(lam[0]) || !(lam[0] > 0) || !isfinite(lam[other]) || !(lam[other] > 0))
                continue;
            if (isfinite(lam[RP3P_FALLBACK_INDEX]) && !(lam[RP3P_FALLBACK_INDEX] > 0) &&
                !twin[j]) {
                /* a negative factor that satisfies eq. 12 is a real but non-physical solution:
                 * dropped (the fallback below would restart Newton from a point that is none) */
                in[9] = lam[0];
                in[10] = lam[1];
                in[11] = lam[2];
                if (rp3p_residual(in, w) <= RP3P_RESIDUAL_TOLERANCE) continue;
            }
            if (!isfinite(lam[RP3P_FALLBACK_INDEX]) || !(lam[RP3P_FALLBACK_INDEX] > 0) ||
                twin[j]) {
                /* the back-substitution failed (0/0 where two solutions share the root, e.g.
                 * two points at equal depth): lambda_k from eq. 12 for its pair with lambda1;
                 * when both roots are positive, both become candidates */
                double qin[10], quad[2], root, lo, hi;
                for (i = 0; i < 9; ++i) qin[i] = gd[i];
                qin[9] = lam[0];
                fallback_scale(qin, quad);
                root = sqrt(quad[1] > 0 ? quad[1] : 0.0);
                lo = quad[0] - root;
                hi = quad[0] + root;
                if (!isfinite(lam[RP3P_FALLBACK_INDEX]) || !(lam[RP3P_FALLBACK_INDEX] > 0)) {
                    lam[RP3P_FALLBACK_INDEX] = lo > 0 ? lo : hi;
                    if (lo > 0 && hi > 0 && root > 0 && nextra < 4) {
                        for (i = 0; i < 3; ++i) extra[nextra][i] = lam[i];
                        extra[nextra++][RP3P_FALLBACK_INDEX] = hi;
                    }
                } else { /* near-double root: keep it, add the root farther from it */
                    const double cur = lam[RP3P_FALLBACK_INDEX];
                    const double far = fabs(hi - cur) >= fabs(lo - cur) ? hi : lo;
                    if (far > 0 && root > 0 && nextra < 4) {
                        for (i = 0; i < 3; ++i) extra[nextra][i] = lam[i];
                        extra[nextra++][RP3P_FALLBACK_INDEX] = far;
                    }
                }
            }
        }
        for (i = 0; i < 3; ++i) start[i] = lam[i];
        near = j >= nroots || twin[j]; /* (the second candidates come from twin roots too) */
        settled = !near;
        res = -1.0; /* residual at the current lam, once computed */
        for (it = 0; it < RP3P_NEWTON_STEPS + RP3P_EXTRA_NEWTON_STEPS; ++it) {
            in[9] = lam[0];
            in[10] = lam[1];
            in[11] = lam[2];
            res = -1.0;
            if (it >= RP3P_NEWTON_STEPS) { /* further steps only while not converged */
                res = rp3p_residual(in, w);
                if (res <= RP3P_CONVERGED_TOLERANCE && settled) break;
                if (it == RP3P_NEWTON_STEPS) {
                    /* the back-substitution of the fallback factor is ill-conditioned where
                     * its denominator vanishes: restart from the other two start values and
                     * the better root of eq. 12 for the fallback factor, if that is better */
                    double trial[12];
                    for (i = 0; i < 9; ++i) trial[i] = in[i];
                    for (i = 0; i < 3; ++i) trial[9 + i] = start[i];
                    trial[9 + RP3P_FALLBACK_INDEX] = lam[RP3P_FALLBACK_INDEX];
                    if (rp3p_better_fallback(trial, gd, w, res) < res) {
                        for (i = 0; i < 3; ++i) lam[i] = in[9 + i] = trial[9 + i];
                        res = rp3p_residual(in, w);
                    }
                    if (res <= RP3P_CONVERGED_TOLERANCE && settled) break;
                }
            }
            newton_step(in, step);
            if (rp3p_finite(step, 3))
                for (i = 0; i < 3; ++i) lam[i] -= step[i];
            /* near a double root a small residual hides a large error (the residual is
             * quadratic in it there): such candidates also need a negligible step */
            if (near)
                settled = fabs(step[0]) + fabs(step[1]) + fabs(step[2]) <=
                          RP3P_STEP_TOLERANCE * (fabs(lam[0]) + fabs(lam[1]) + fabs(lam[2]));
            else if (it == RP3P_NEWTON_STEPS - 1 &&
                     fabs(step[0]) + fabs(step[1]) + fabs(step[2]) <=
                         RP3P_ACCEPT_STEP_TOLERANCE *
                             (fabs(lam[0]) + fabs(lam[1]) + fabs(lam[2]))) {
                /* away from a double root Newton converges quadratically: after a step this
                 * small the error is of the order of its square, below rounding */
                accepted = 1;
                break;
            }
            res = -1.0;
        }
        in[9] = lam[0];
        in[10] = lam[1];
        in[11] = lam[2];
        if (res < 0 && !accepted) res = rp3p_residual(in, w);
        conv = accepted || res <= RP3P_RESIDUAL_TOLERANCE;
        if (!conv || !rp3p_finite(lam, 3) || !(lam[0] > 0) || !(lam[1] > 0) || !(lam[2] > 0))
            continue;
        { /* an object point (nearly) at the projection centre is not imaged */
            const double lo = lam[0] < lam[1] ? (lam[0] < lam[2] ? lam[0] : lam[2])
                                              : (lam[1] < lam[2] ? lam[1] : lam[2]);
            const double hi = lam[0] > lam[1] ? (lam[0] > lam[2] ? lam[0] : lam[2])
                                              : (lam[1] > lam[2] ? lam[1] : lam[2]);
            if (!(lo > RP3P_MIN_SCALE_RATIO * hi)) continue;
        }
        /* two solutions close to one double root can both be missed by Newton from the twin
         * starts: from a converged near candidate also start at the second root along the
         * null direction of J (duplicates are dropped below) */
        if (near && !(j >= nroots && second[j - nroots]) && nextra < 4 &&
            rp3p_second_root(gd, lam, extra[nextra]))
            second[nextra++] = 1;

        /* rotation and centre by aligning the triangles of eq. 6 (derivations.alignment) */
        for (i = 0; i < 3; ++i) ain[9 + i] = cin[12 + i] = lam[i];
        alignment(ain, r);
        if (rp3p_orthonormalise(r) <= RP3P_ORTHOGONALITY_TOLERANCE) {
            for (i = 0; i < 9; ++i) cin[i] = r[i];
            mean_centre(cin, mean);
        } else {
            /* R^T maps the object sides onto the camera sides exactly, so R d_k = (I + E) D_k:
             * a large defect E means lambda that eq. 12 fixes poorly or a near-degenerate
             * object triangle (B^-1 large); one step does not make such an R a rotation, and
             * its centres agree whether it is one or not: the triad of eq. 6 instead
             * (orthogonal by construction), kept only if it reprojects (rp3p_backward) */
            double cen[9], range[3];
            if (!have_frame) { /* the object side of the triad, once per problem */
                rp3p_frame(obj, objframe);
                have_frame = 1;
            }
            for (i = 0; i < 3; ++i) /* |lambda_i v_i|^2 */
                range[i] = lam[i] * lam[i] *
                           (data[2 * i] * data[2 * i] + data[2 * i + 1] * data[2 * i + 1] + 1.0);
            rp3p_triad(obj, objframe, data, lam, r, cen);
            if (!(rp3p_backward(cen, range, mean) <= RP3P_BACKWARD_LIMIT * RP3P_BACKWARD_LIMIT))
                continue;
        }
        if (!rp3p_finite(r, 9) || !rp3p_finite(mean, 3)) continue;

        /* undo the normalisation; drop duplicates; insert by increasing lambda_1 */
        for (i = 0; i < 3; ++i) lam_out[i] = lam[i]; /* normalised: no overflow below */
        size2 = lam_out[0] * lam_out[0] + lam_out[1] * lam_out[1] + lam_out[2] * lam_out[2];
        for (pos = 0; pos < count; ++pos) { /* |gap|^2 <= 2 tol^2 (|l|^2 + |l'|^2) */
            const double g0 = sol_lam[pos][0] - lam_out[0], g1 = sol_lam[pos][1] - lam_out[1];
            const double g2 = sol_lam[pos][2] - lam_out[2];
            if (g0 * g0 + g1 * g1 + g2 * g2 <= 2.0 * RP3P_DUPLICATE_TOLERANCE *
                                                    RP3P_DUPLICATE_TOLERANCE *
                                                    (size2 + sol_size2[pos]))
                dup = 1;
        }
        if (dup || count == 4) continue;
        pos = count;
        while (pos > 0 && sol_lam[pos - 1][0] > lam_out[0]) {
            for (i = 0; i < 3; ++i) {
                sol_lam[pos][i] = sol_lam[pos - 1][i];
                sol_size2[pos] = sol_size2[pos - 1];
                centre[pos][i] = centre[pos - 1][i];
                for (c = 0; c < 3; ++c) rotation[pos][i][c] = rotation[pos - 1][i][c];
            }
            --pos;
        }
        sol_size2[pos] = size2;
        for (i = 0; i < 3; ++i) {
            sol_lam[pos][i] = lam_out[i];
            centre[pos][i] = centroid[i] + scale * mean[i];
            for (c = 0; c < 3; ++c) rotation[pos][i][c] = r[3 * i + c];
        }
        ++count;
    }
    if (scales != NULL) /* lambda for (x/z, y/z, -1) and a unit object scale -> input units */
        for (j = 0; j < count; ++j)
            for (i = 0; i < 3; ++i) scales[j][i] = sol_lam[j][i] * (scale * inv_z);
    return count;
}
"""


def outputs() -> dict[Path, str]:
    """Every generated file and its content (the P3P solver and the classical method)."""
    from derivations import codegen_classical  # imports this module: keep the import local

    return {
        GENERATED / "kernels.py": numpy_source(),
        GENERATED / "c" / "resection_p3p.h": c_header(),
        GENERATED / "c" / "resection_p3p.c": c_source(),
        **codegen_classical.outputs(),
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
