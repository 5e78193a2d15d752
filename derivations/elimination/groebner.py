"""Lex Gröbner bases of eq. 12 (λ3 > λ2 > λ1) with sympy.

Two ways:

* :func:`lex_basis` — ``sympy.groebner(..., order="lex")`` directly. Milliseconds on exact
  rational instances; on the symbolic cosine form it did not finish in 300 s (measured with
  sympy 1.14), and grevlex followed by sympy's ``fglm`` took about 20 s even with d12 = 1.
* :func:`symbolic_lex_basis` — the formulation that gets the symbolic basis in seconds:
  a grevlex basis over QQ(parameters) (sympy, fraction-free afterwards), then the change to
  lex done by hand with the structure of eq. 12: the system is invariant under λ ↦ −λ, so the
  quotient algebra A = Q[λ]/I splits into an even and an odd half (4 + 4 dimensions).
  The eliminant is the characteristic polynomial of multiplication by t = λ1² on the even
  half (4×4, division-free), and λ2 = λ1·P(λ1²), λ3 = λ1·Q(λ1²) come from two 4×4 linear
  systems on the odd half solved by Cramer's rule over the polynomial ring Z[parameters] —
  no rational-function arithmetic in the change of order.

* :func:`gram_lex_basis` — the coordinate (Gram) form's symbolic basis, from the cosine one by
  the unit-ray substitution (sympy's direct route and ours on the 9-parameter Gram system
  itself did not finish in 300 s).

Certificate (checked on every call, raised on failure): 1, t, t², t³ and λ1, λ1³, λ1⁵, λ1⁷
are bases of the two halves (determinants ≠ 0), so λ1 generates A and its minimal polynomial
has degree dim A; Cramer's solutions are verified by multiplying back. The resulting set
{E(λ1), λ2 − λ1P, λ3 − λ1Q} lies in I, has leading monomials λ1⁸, λ2, λ3 (pairwise coprime,
hence a Gröbner basis) and a quotient of the same dimension as I's, hence generates I: it is
the reduced lex basis (over the field of parameters, i.e. for generic parameter values).
"""

from __future__ import annotations

import itertools
import time
from dataclasses import dataclass, field
from functools import cache

import sympy as sp
from sympy.polys.groebnertools import groebner as _buchberger
from sympy.polys.matrices import DomainMatrix
from sympy.polys.orderings import grevlex
from sympy.polys.rings import ring as poly_ring

from derivations.elimination.common import primitive_in
from derivations.elimination.resultants import Route


def lex_basis(system: tuple[sp.Expr, ...], lams: tuple[sp.Symbol, ...]) -> sp.GroebnerBasis:
    """sympy's lex basis, λ3 > λ2 > λ1 (fast on exact instances only)."""
    l1, l2, l3 = lams
    return sp.groebner(list(system), l3, l2, l1, order="lex")


@dataclass(frozen=True)
class Shape:
    """The shape of a lex basis: E(λ1), and λ2, λ3 as polynomials in λ1."""

    eliminant: sp.Poly  # primitive, in λ1
    lam2: sp.Expr  # λ2 = lam2(λ1) on the variety (reduced modulo E)
    lam3: sp.Expr
    even_eliminant: bool
    odd_back_substitution: bool


def shape(basis: list[sp.Expr], lams: tuple[sp.Symbol, ...]) -> Shape:
    """Read the shape-lemma form off a reduced lex basis; ValueError if it is not of it."""
    l1, l2, l3 = lams
    if len(basis) != 3:
        raise ValueError(f"basis: {len(basis)} elements, shape form has 3")
    by_lead = {}
    for g in basis:
        p = sp.Poly(g, l3, l2, l1)  # one conversion per element: symbolic ones are large
        by_lead[p.monoms(order="lex")[0][:2]] = p
    try:
        p3, p2, pe = by_lead[(1, 0)], by_lead[(0, 1)], by_lead[(0, 0)]
    except KeyError as err:
        raise ValueError(f"basis: leading monomials are not λ3, λ2, λ1^k ({err})") from None
    sol, odd = {}, True
    for name, p, var, lead in (("λ3", p3, l3, (1, 0, 0)), ("λ2", p2, l2, (0, 1, 0))):
        terms = dict(p.terms())
        lc = terms.pop(lead, None)
        if lc is None or any(m[:2] != (0, 0) for m in terms):
            raise ValueError(f"basis: the {name} element is not {name} − (polynomial in λ1)")
        odd = odd and all(m[2] % 2 == 1 for m in terms)
        tail = sp.Add(*(c * l1 ** m[2] for m, c in terms.items()))
        sol[var] = -tail if lc == 1 else -tail / lc  # not expanded: symbolic ones are large
    _, elim = primitive_in(pe.as_expr(), l1)
    even = all(m[0] % 2 == 0 for m in elim.monoms())
    return Shape(elim, sol[l2], sol[l3], even, odd)


@dataclass(frozen=True)
class SymbolicBasis:
    """The reduced lex basis in fraction-free form: den·λk − num(λ1), and E(λ1).

    ``elements`` are polynomials over Z[parameters] (content removed); dividing each by its
    leading coefficient gives the reduced (monic) lex basis. ``timings`` in seconds.
    """

    elements: tuple[sp.Expr, sp.Expr, sp.Expr]  # (λ3 element, λ2 element, eliminant)
    standard_monomials: int
    timings: dict[str, float] = field(default_factory=dict)


def symbolic_lex_basis(system: tuple[sp.Expr, ...], lams: tuple[sp.Symbol, ...]) -> SymbolicBasis:
    """Reduced lex basis of eq. 12 with symbolic coefficients (see the module docstring)."""
    l1, l2, l3 = lams
    params = sorted(set().union(*(f.free_symbols for f in system)) - set(lams), key=str)
    K = sp.ZZ.frac_field(*params)  # = QQ(params); its ring Z[params] has faster arithmetic
    PR = K.get_ring()
    timings: dict[str, float] = {}
    t0 = time.perf_counter()
    R, x3, x2, x1 = poly_ring([l3, l2, l1], K, grevlex)
    F = [R(sp.Poly(f, l3, l2, l1, domain=K).as_dict()) for f in system]
    G = _buchberger(F, R)
    timings["grevlex"] = time.perf_counter() - t0

    t1 = time.perf_counter()
    leads = [g.LM for g in G]
    # standard monomials (finite: I is zero-dimensional); every one has total degree <= 3
    std = [
        m
        for m in ((a, b, c) for a in range(4) for b in range(4) for c in range(8))
        if not any(all(mi >= li for mi, li in zip(m, lead, strict=True)) for lead in leads)
    ]
    n = len(std)
    if n != 8 or any(sum(m) > 7 for m in std):
        raise RuntimeError(f"symbolic_lex_basis: {n} standard monomials, expected 8 (Bezout)")

    def nf(p):
        return p.rem(G)

    tt = nf(x1 * x1)
    even_powers = [R.one, tt]
    while len(even_powers) < 5:
        even_powers.append(nf(even_powers[-1] * tt))
    odd_powers = [nf(x1 * p) for p in even_powers[:4]]
    n2, n3 = nf(x2), nf(x3)
    timings["normal forms"] = time.perf_counter() - t1

    t2 = time.perf_counter()
    even_std = [m for m in std if sum(m) % 2 == 0]
    odd_std = [m for m in std if sum(m) % 2 == 1]

    def cleared(p, mons):
        vals = [p.get(m, K.zero) for m in mons]
        lcm = PR.one
        for val in vals:
            lcm = PR.lcm(lcm, val.denom)
        return [PR.exquo(val.numer * lcm, val.denom) for val in vals], lcm

    def cramer(cols, rhs):
        """x with Σ x_k col_k = rhs: (numerators, common denominator), verified."""
        a = DomainMatrix([[c[r] for c in cols] for r in range(len(rhs))], (len(rhs),) * 2, PR)
        det = a.det()
        if det == PR.zero:
            raise RuntimeError("symbolic_lex_basis: λ1 does not generate the quotient algebra")
        nums = []
        for k in range(len(cols)):
            rows = [
                [rhs[r] if c == k else cols[c][r] for c in range(len(cols))]
                for r in range(len(rhs))
            ]
            nums.append(DomainMatrix(rows, a.shape, PR).det())
        check = a * DomainMatrix([[v] for v in nums], (len(nums), 1), PR)
        if check != DomainMatrix([[det * v] for v in rhs], (len(rhs), 1), PR):
            raise RuntimeError("symbolic_lex_basis: Cramer check failed")
        return nums, det

    # eliminant: characteristic polynomial of multiplication by t = λ1² on the even half
    mt = DomainMatrix(
        [[nf(tt * R({m: K.one})).get(r, K.zero) for m in even_std] for r in even_std],
        (len(even_std),) * 2,
        K,
    )
    charpoly = mt.charpoly()  # monic, highest degree first
    # cyclicity: 1, t, t², t³ span the even half (so λ1 generates A)
    ecols = [cleared(p, even_std)[0] for p in even_powers[:4]]
    if DomainMatrix([[c[r] for c in ecols] for r in range(4)], (4, 4), PR).det() == PR.zero:
        raise RuntimeError("symbolic_lex_basis: λ1 does not generate the quotient algebra")
    # back-substitution on the odd half: λk = Σ a_k λ1^(2k+1), a_k = L_k num_k / (L det)
    ocols = [cleared(p, odd_std) for p in odd_powers]
    back = []
    for rhs_poly in (n2, n3):
        b, lb = cleared(rhs_poly, odd_std)
        num, den = cramer([c for c, _ in ocols], b)
        lead = lb * den
        tail = [ocols[k][1] * num[k] for k in range(4)]
        g = lead
        for c in tail:
            g = PR.gcd(g, c)
        back.append((PR.exquo(lead, g), [PR.exquo(c, g) for c in tail]))
    timings["change of order"] = time.perf_counter() - t2

    t3 = time.perf_counter()
    to = PR.to_sympy
    elements = []
    for var, (lead, tail) in ((l3, back[1]), (l2, back[0])):
        elements.append(to(lead) * var - sum(to(c) * l1 ** (2 * k + 1) for k, c in enumerate(tail)))
    # E(λ1) = charpoly(λ1²), cleared of denominators (primitive over Z[parameters])
    cp = [K.convert(c) for c in charpoly]
    lcm = PR.one
    for c in cp:
        lcm = PR.lcm(lcm, c.denom)
    cpz = [PR.exquo(c.numer * lcm, c.denom) for c in cp]
    g = cpz[0]
    for c in cpz[1:]:
        g = PR.gcd(g, c)
    deg = len(cpz) - 1
    elements.append(sum(to(PR.exquo(c, g)) * l1 ** (2 * (deg - k)) for k, c in enumerate(cpz)))
    timings["assembly"] = time.perf_counter() - t3
    timings["total"] = time.perf_counter() - t0
    return SymbolicBasis(tuple(elements), n, timings)


def groebner_eliminant(system: tuple[sp.Expr, ...], lams: tuple[sp.Symbol, ...]) -> Route:
    """The univariate element of the lex basis: sympy's on instances, ours when symbolic."""
    l1 = lams[0]
    symbolic = bool(set().union(*(f.free_symbols for f in system)) - set(lams))
    if symbolic:
        basis = symbolic_lex_basis(system, lams)
        elim = basis.elements[2]
        note = "grevlex + parity change of order (symbolic_lex_basis)"
    else:
        gb = lex_basis(system, lams)
        elim = multiplication_charpoly(gb, lams)
        note = "sympy.groebner, order='lex'; characteristic polynomial of multiplication by λ1"
    content, prim = primitive_in(elim, l1)
    return Route("groebner", elim, sp.factor(content), prim, note)


def standard_monomials(gb: sp.GroebnerBasis) -> list[tuple[int, ...]]:
    """Exponent vectors (in the basis's generators) of the monomials no leading monomial of
    ``gb`` divides: a basis of the quotient ring, finite for a zero-dimensional ideal."""
    if not gb.is_zero_dimensional:
        raise ValueError("system: the solutions form a curve (the ideal is not zero-dimensional)")
    leads = [sp.Poly(g, *gb.gens).monoms(order=gb.order)[0] for g in gb.exprs]
    # a pure power x_k^e of each generator leads some element: exponents stay below e
    bounds = [
        min(m[k] for m in leads if all(m[j] == 0 for j in range(len(m)) if j != k))
        for k in range(len(gb.gens))
    ]
    return [
        e
        for e in itertools.product(*(range(b) for b in bounds))
        if not any(all(e[k] >= m[k] for k in range(len(e))) for m in leads)
    ]


def multiplication_charpoly(gb: sp.GroebnerBasis, lams: tuple[sp.Symbol, ...]) -> sp.Expr:
    """det(λ1 I − M) for the matrix M of multiplication by λ1 on the quotient ring of the
    ideal of ``gb`` (zero-dimensional; ``ValueError`` otherwise). By Stickelberger's theorem its
    roots are the λ1 of the solutions, each as often as the solution's multiplicity, as in the
    resultant routes. The univariate element of the lex basis has the same roots but is the
    minimal polynomial: where solutions are multiple (symmetric configurations) it counts them
    fewer times."""
    l1 = lams[0]
    basis = standard_monomials(gb)
    index = {e: k for k, e in enumerate(basis)}
    gens = gb.gens
    monomial = [sp.Mul(*(g**p for g, p in zip(gens, e, strict=True))) for e in basis]
    m = sp.zeros(len(basis), len(basis))
    for col, mono in enumerate(monomial):
        _, remainder = gb.reduce(sp.expand(l1 * mono))
        for exps, coeff in sp.Poly(remainder, *gens).terms():
            m[index[exps], col] = coeff
    coefficients = m.charpoly().all_coeffs()  # (PurePoly: its generator is a plain symbol)
    return sp.Poly(coefficients, l1).as_expr()


@cache
def gram_lex_basis() -> dict[sp.Symbol, sp.Expr]:
    """Reduced lex basis of eq. 12 in Gram form (coordinate data), symbolic: λ2, λ3 as
    polynomials in λ1 (eliminant: :func:`derivations.elimination.eliminant.eliminant`).

    Obtained from the cosine form's basis (:func:`symbolic_lex_basis`) by the unit-ray
    substitution s_i = λ_i r_i, cos γ_ij = g_ij/(r_i r_j), q_ij = D_ij with r_i = √g_ii. The
    substitution is a diagonal change of variables over QQ(g, D)(r1, r2, r3): it keeps lex
    leading monomials, so it maps the reduced basis to the reduced basis of the Gram ideal over
    that extension — which, the ideal being defined over QQ(g, D), has its coefficients there.
    Checked: every coefficient is even in each r_i (raises otherwise) before r_i² → g_ii.
    About 12 s.
    """
    from derivations.elimination import systems

    s = [systems.S[i] for i in (3, 2, 1)]
    basis = symbolic_lex_basis(systems.cosine_system(), (s[2], s[1], s[0]))
    r = {i: sp.Symbol(f"r_{i}", positive=True) for i in (1, 2, 3)}
    sub = systems.cosine_to_gram(roots=r)
    back = {r[i]: sp.sqrt(systems.gram(i, i)) for i in (1, 2, 3)}
    l1 = systems.lam[1]
    out = {}
    for element, (lead_m, k) in zip(
        basis.elements[:2], (((1, 0, 0), 3), ((0, 1, 0), 2)), strict=True
    ):
        terms = dict(sp.Poly(element, *s).terms())
        lead = sp.together(terms.pop(lead_m).xreplace(sub) * r[k])
        poly = sp.S.Zero
        for m, c in terms.items():
            coeff = sp.cancel(sp.together(c.xreplace(sub) * r[1] ** m[2]) / lead)
            num, den = sp.fraction(coeff)
            for part in (num, den):
                if any(e % 2 for mono in sp.Poly(part, *r.values()).monoms() for e in mono):
                    raise AssertionError("gram_lex_basis: an odd power of √g_ii survived")
            poly += -coeff.xreplace(back) * l1 ** m[2]
        out[systems.lam[k]] = poly
    return out
