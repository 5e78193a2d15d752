"""The classical method: collinearity equations in ω-φ-κ and their Taylor linearisation.

The classical space resection the paper compares against (section 6) writes eq. 1 with the
rotation in ω-φ-κ angles, solves it for the image coordinates (the "collinearity equations"),
linearises them by a first-order Taylor series in the six exterior orientation parameters
(X0, Y0, Z0, ω, φ, κ) and iterates from approximate values. Everything here is built by sympy
from eq. 1 (:func:`derivations.collinearity.collinearity`'s model, ``symbols.image_vector``):

* :func:`elementary_rotation` — right-handed rotation about a coordinate axis:
  :func:`derivations.cayley.rodrigues` at the unit vector e_k (K = ``skew(e_k)``, the skew
  matrix of eq. 3; proved there to be exp(θK));
* :func:`opk_rotation` — R = R_X(ω) R_Y(φ) R_Z(κ) (image → object), the convention of
  :mod:`resection.rotations` (checked there numerically against this product);
* :func:`camera_vector` — u = Rᵀ (X − X0), eq. 1 multiplied by Rᵀ: u = λ (x, y, −z);
* :func:`collinearity_equations` — the third row gives λ = −u₃/z; the first two then give
  x = −z u₁/u₃, y = −z u₂/u₃ (:func:`derivations.collinearity.luhmann_form` with this R).
  :func:`collinearity_check` proves that these satisfy eq. 1;
* :func:`design_matrix` — the 2×6 Jacobian ∂(x, y)/∂(X0, Y0, Z0, ω, φ, κ) of one point
  (``sympy.Matrix.jacobian``): the coefficients of the Taylor-linearised observation equations;
* :func:`reduced` — any of these in the reduced coordinates ΔX = X − X0 (substitution
  X = X0 + ΔX); :func:`reduction_check` proves that X0 then drops out and that the centre
  columns of the design matrix are −∂(x, y)/∂ΔX.

The generator (:mod:`derivations.codegen.classical`) prints them in the reduced coordinates,
with the sines and cosines of the three angles as inputs (one evaluation per iteration, not
per point). Reduced, because the derived expressions are partly expanded (X sin φ − X0 sin φ,
from ``sympy.solve``), which cancels at UTM-sized coordinates (X ≈ 5e5 m).

The numeric studies of section 6 (notebook 07: convergence basin, iteration counts, noise,
timings) run the numpy runtime and live there, in :mod:`resection.studies`.
"""

from __future__ import annotations

from functools import cache

import sympy as sp

from derivations import cayley
from derivations import symbols as s

#: The three angles of the ω-φ-κ convention.
omega, phi, kappa = sp.symbols("omega phi kappa", real=True)
ANGLES = (omega, phi, kappa)

#: One generic point: reduced image coordinates and object coordinates (no index).
xp, yp = sp.symbols("x y", real=True)
Xp, Yp, Zp = sp.symbols("X Y Z", real=True)

#: Reduced object coordinates ΔX = X − X0, ΔY = Y − Y0, ΔZ = Z − Z0 (the kernel's inputs).
dXp, dYp, dZp = sp.symbols("dX dY dZ", real=True)
REDUCED = (dXp, dYp, dZp)

#: The six unknowns in the classical order: projection centre, then ω, φ, κ.
PARAMETERS = (*s.CENTRE, *ANGLES)

#: Sines and cosines of the angles, the generated kernel's inputs.
COS = {a: sp.Symbol(f"c{a.name[0]}", real=True) for a in ANGLES}
SIN = {a: sp.Symbol(f"s{a.name[0]}", real=True) for a in ANGLES}
TRIG = {**{sp.cos(a): COS[a] for a in ANGLES}, **{sp.sin(a): SIN[a] for a in ANGLES}}


def elementary_rotation(angle: sp.Expr, axis: int) -> sp.Matrix:
    """Right-handed rotation by ``angle`` about coordinate axis 0 (X), 1 (Y) or 2 (Z).

    Rodrigues' form exp(θK) = I + sin θ K + (1 − cos θ) K² (:func:`cayley.rodrigues`, proved
    there for every unit axis) at the unit vector e_axis, so nothing is typed entry by entry.
    """
    e = [0, 0, 0]
    e[axis] = 1
    return cayley.rodrigues(sp.sin(angle), sp.cos(angle), tuple(e))


@cache
def opk_rotation() -> sp.Matrix:
    """R = R_X(ω) R_Y(φ) R_Z(κ), image → object as in eq. 1."""
    rx, ry, rz = (elementary_rotation(a, k) for k, a in enumerate(ANGLES))
    return rx * ry * rz


@cache
def orthogonality() -> sp.Matrix:
    """RᵀR − I for :func:`opk_rotation`, simplified (must be zero: Rᵀ inverts R)."""
    r = opk_rotation()
    return (r.T * r - sp.eye(3)).applyfunc(sp.trigsimp)


def object_point() -> sp.Matrix:
    return sp.Matrix([Xp, Yp, Zp])


def image_vector() -> sp.Matrix:
    """(x, y, −z) of eq. 1 for the generic point."""
    return sp.Matrix([xp, yp, -s.z])


@cache
def camera_vector() -> sp.Matrix:
    """u = Rᵀ (X − X0): eq. 1 multiplied on the left by Rᵀ, which gives u = λ (x, y, −z)."""
    return opk_rotation().T * (object_point() - s.centre())


@cache
def collinearity_equations() -> tuple[sp.Expr, sp.Expr]:
    """(x, y) as functions of the object point and the six unknowns.

    From u = λ (x, y, −z): the third row gives λ = −u₃/z, the first two x = u₁/λ, y = u₂/λ.
    The same equations as :func:`collinearity.luhmann_form` with this R (a test checks they
    cancel to each other), kept in this expression form: the generated kernel is printed from
    it, and Luhmann's −z u₁/u₃ would print a different (equal) expression.
    """
    u = camera_vector()
    lam = scale_factor()
    return (u[0] / lam, u[1] / lam)


@cache
def scale_factor() -> sp.Expr:
    """λ of eq. 1 from its third row u₃ = −λ z (solved by sympy): −u₃/z, positive in front of
    the camera."""
    lam = sp.Symbol("lam")
    return sp.solve(sp.Eq(camera_vector()[2], -s.z * lam), lam)[0]


#: Names of the design-matrix columns in the generated kernel's outputs.
PARAMETER_NAMES = ("X0", "Y0", "Z0", "omega", "phi", "kappa")


@cache
def kernel_outputs() -> tuple[tuple[str, sp.Expr], ...]:
    """(name, expression) of every output of the generated collinearity kernel, before the
    reduction: x, y (:func:`collinearity_equations`), λ (:func:`scale_factor`) and the design
    matrix ∂(x, y)/∂(X0, Y0, Z0, ω, φ, κ) row by row."""
    xe, ye = collinearity_equations()
    jac = design_matrix()
    outputs = [("x", xe), ("y", ye), ("lam", scale_factor())]
    for row, coord in enumerate(("x", "y")):
        outputs += [(f"d{coord}_d{n}", jac[row, col]) for col, n in enumerate(PARAMETER_NAMES)]
    return tuple(outputs)


@cache
def collinearity_check() -> sp.Matrix:
    """Eq. 1's residual X − X0 − λ R (x, y, −z) at x, y of :func:`collinearity_equations` and
    λ = −u₃/z, simplified: zero proves the collinearity equations are eq. 1 solved for x, y."""
    xe, ye = collinearity_equations()
    lam = scale_factor()
    v = sp.Matrix([xe, ye, -s.z])
    res = object_point() - s.centre() - lam * opk_rotation() * v
    return res.applyfunc(lambda e: sp.trigsimp(sp.cancel(sp.expand(e))))


@cache
def design_matrix() -> sp.Matrix:
    """2×6 Jacobian ∂(x, y)/∂(X0, Y0, Z0, ω, φ, κ) of :func:`collinearity_equations`."""
    return sp.Matrix(collinearity_equations()).jacobian(PARAMETERS)


def _translated(expr: sp.Expr) -> sp.Expr:
    """``expr`` with the object point X = X0 + ΔX (X0 still in it)."""
    shifted = (c + d for c, d in zip(s.CENTRE, REDUCED, strict=True))
    return sp.sympify(expr).xreplace(dict(zip((Xp, Yp, Zp), shifted, strict=True)))


def reduced(expr: sp.Expr) -> sp.Expr:
    """``expr`` (a function of X − X0 only) in the reduced coordinates ΔX = X − X0.

    Substitutes X = X0 + ΔX, then X0 = 0 — legitimate because the substituted expression does
    not depend on X0 (proved by :func:`reduction_check`); unlike expanding until X0 cancels,
    this keeps the derived expression's form.
    """
    return _translated(expr).xreplace(dict.fromkeys(s.CENTRE, sp.Integer(0)))


@cache
def reduction_check() -> tuple[sp.Matrix, sp.Matrix]:
    """(∂/∂(X0, Y0, Z0) of x, y, λ and the design matrix after X = X0 + ΔX; the reduced
    design matrix's centre columns + ∂(x, y)/∂ΔX of the reduced collinearity equations), in
    the sine/cosine symbols.

    Both zero (``derivations.exact.is_zero``) prove the reduction: the first that every
    kernel output depends on X and X0 only through X − X0 (so :func:`reduced` may set
    X0 = 0), the second that the kernel's ∂/∂(X0, Y0, Z0) columns, derived with respect to
    the centre, are minus the Jacobian with respect to the reduced coordinates.
    """
    xe, ye = collinearity_equations()
    outputs = sp.Matrix([e for _, e in kernel_outputs()])
    invariance = _translated(outputs).jacobian(s.CENTRE).applyfunc(to_trig_symbols)
    xy = sp.Matrix([reduced(xe), reduced(ye)])
    centre_columns = design_matrix()[:, :3].applyfunc(reduced)
    chain = (centre_columns + xy.jacobian(REDUCED)).applyfunc(to_trig_symbols)
    return invariance, chain


def to_trig_symbols(expr: sp.Expr) -> sp.Expr:
    """Replace cos ω, sin ω, … by the symbols cω, sω, … (the kernel's inputs)."""
    out = sp.sympify(expr).xreplace(TRIG)
    if out.has(*ANGLES):
        raise RuntimeError("an angle survived outside sin/cos")
    return out


@cache
def axis_flip() -> sp.Matrix:
    """The fixed matrix F with x_cam = F Rᵀ (X − X0) between eq. 1 and OpenCV's camera frame.

    OpenCV's ray through pixel (u, v) is (u − cx, v − cy, f) (+z forward, v down). With pixels
    u − cx = x, v − cy = −y (image y up) and f = z, a diagonal F must map eq. 1's ray (x, y, −z)
    onto it for every x, y: solved here for the diagonal. det F = +1 (checked), so F is a
    rotation (a half turn about x) and R_c = F Rᵀ is a rotation too.
    """
    d = sp.symbols("d1:4")
    f_mat = sp.diag(*d)
    ours = image_vector()
    theirs = sp.Matrix([xp, -yp, s.z])
    # each row must vanish identically in x, y, z: all its coefficients are zero
    eqs = [c for row in f_mat * ours - theirs for c in sp.Poly(row, xp, yp, s.z).coeffs()]
    sol = sp.solve(eqs, d, dict=True)
    if len(sol) != 1:
        raise RuntimeError("axis flip not unique")
    flip = f_mat.subs(sol[0])
    if flip.det() != 1:
        raise RuntimeError("axis flip is not a rotation")
    return flip
