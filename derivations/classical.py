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


# ---------------------------------------------------------------------------------------------
# Section 6 of the paper measured: numeric studies on synthetic aerial blocks (notebook 07).
# They call the runtime (imported lazily so that ``python -m derivations`` stays light).
# ---------------------------------------------------------------------------------------------

#: Synthetic near-vertical aerial photograph: camera constant (mm), half image format (mm),
#: flying height above the mean ground (m), relief (m), number of control points.
AERIAL = {"z": 153.0, "half_format": 100.0, "height": 1500.0, "relief": 150.0, "n": 8}


def aerial_scene(rng, tilt_deg: float = 3.0, **overrides):
    """(image (n, 2) mm, objects (n, 3) m, R, X0) of a random near-vertical photograph.

    ω, φ uniform in ±``tilt_deg``, κ uniform in (−180°, 180°]; image points uniform over the
    format, ground heights uniform in ±relief/2; object points from eq. 1 forward.
    """
    import numpy as np

    from resection import rotations

    p = {**AERIAL, **overrides}
    n, z = int(p["n"]), p["z"]
    tilt = np.radians(tilt_deg)
    opk = np.array([rng.uniform(-tilt, tilt), rng.uniform(-tilt, tilt), rng.uniform(-np.pi, np.pi)])
    rot = rotations.opk_to_matrix(opk)
    centre = np.array([rng.uniform(-1e3, 1e3), rng.uniform(-1e3, 1e3), p["height"]])
    image = rng.uniform(-p["half_format"], p["half_format"], (n, 2))
    rays = np.c_[image, np.full(n, -z)] @ rot.T
    heights = rng.uniform(-p["relief"] / 2, p["relief"] / 2, n)
    lam = (heights - centre[2]) / rays[:, 2]  # intersect each ray with its ground height
    objects = centre + lam[:, None] * rays
    return image, objects, rot, centre


def textbook_approximations(image, objects, z: float):
    """Approximate values as the textbooks form them (vertical photo): ω = φ = 0, κ from the
    direction of the first image line against its ground line, X0, Y0 at the centroid of the
    control points, Z0 = mean height + photo scale × z (scale from that line)."""
    import numpy as np

    d_img, d_obj = image[1] - image[0], objects[1, :2] - objects[0, :2]
    scale = np.linalg.norm(d_obj) / np.linalg.norm(d_img)
    kappa = np.arctan2(d_obj[1], d_obj[0]) - np.arctan2(d_img[1], d_img[0])
    kappa = (kappa + np.pi) % (2 * np.pi) - np.pi
    centre = np.r_[objects[:, :2].mean(axis=0), objects[:, 2].mean() + scale * z]
    return centre, np.array([0.0, 0.0, kappa])


def pose_error(rotation, centre, true_rotation, true_centre) -> tuple[float, float]:
    """(rotation error in degrees, centre error in object units).

    The angle θ of R_trueᵀ R from ‖R − R_true‖_F = 2√2 sin(θ/2) (accurate near 0, unlike
    arccos of the trace).
    """
    import numpy as np

    s = np.linalg.norm(rotation - true_rotation) / (2 * np.sqrt(2))
    angle = 2 * np.arcsin(np.clip(s, 0.0, 1.0))
    return float(np.degrees(angle)), float(np.linalg.norm(centre - true_centre))


def convergence_basin(errors_deg, trials: int, seed: int = 0, centre_error: float = 0.0):
    """Fraction of classical solves that converge *to the true pose*, per initial error.

    For each error e (degrees) and trial: a random photograph (:func:`aerial_scene`, noise
    free), initial rotation R_true · (rotation by e about a random axis), initial centre the
    true one moved by ``centre_error`` × flying height in a random direction. Success: the
    classical method reports convergence *and* lands within 1e-6° and 1e-6 m of the truth.
    Returns dict with ``converged`` (fraction), ``wrong`` (fraction reporting convergence to
    another pose), ``iterations`` (mean over successes, NaN if none), per error.
    """
    import numpy as np

    from resection import resect_classical, rotations

    rng = np.random.default_rng(seed)
    out = {"converged": [], "wrong": [], "iterations": []}
    for e in errors_deg:
        ok, wrong, its = 0, 0, []
        for _ in range(trials):
            image, objects, rot, centre = aerial_scene(rng)
            axis = rng.normal(size=3)
            start_r = rot @ rotations.axis_angle_to_matrix(axis, np.radians(e))
            d = rng.normal(size=3)
            start_c = centre + centre_error * AERIAL["height"] * d / np.linalg.norm(d)
            res = resect_classical(
                image, objects, AERIAL["z"], start_c, rotations.matrix_to_opk(start_r)
            )
            ang, dist = pose_error(res.rotation, res.centre, rot, centre)
            if res.converged and ang < 1e-6 and dist < 1e-6:
                ok += 1
                its.append(res.iterations)
            elif res.converged:
                wrong += 1
        out["converged"].append(ok / trials)
        out["wrong"].append(wrong / trials)
        out["iterations"].append(float(np.mean(its)) if its else float("nan"))
    return {k: np.array(v) for k, v in out.items()}


def iteration_counts(trials: int, seed: int = 1, sigma: float = 0.005):
    """Iterations of the classical method from textbook approximations and of the refinement
    after the direct start, on noisy photographs (σ in mm). Returns dict of arrays
    (``classical``, ``refinement``) and the fraction of classical solves that converged."""
    import numpy as np

    from resection import resect, resect_classical

    rng = np.random.default_rng(seed)
    cl, rf, conv = [], [], 0
    for _ in range(trials):
        image, objects, _, _ = aerial_scene(rng)
        noisy = image + rng.normal(0, sigma, image.shape)
        c0, a0 = textbook_approximations(noisy, objects, AERIAL["z"])
        res = resect_classical(noisy, objects, AERIAL["z"], c0, a0)
        if res.converged:
            conv += 1
            cl.append(res.iterations)
        rf.append(resect(noisy, objects, AERIAL["z"]).iterations)
    return {"classical": np.array(cl), "refinement": np.array(rf), "converged": conv / trials}


def noise_study(sigmas, trials: int, seed: int = 2):
    """RMS pose errors against image noise σ (mm) for the direct solution (best P3P triple, no
    refinement), the classical method (textbook approximations; converged runs only) and the
    direct solution + least-squares refinement. Returns dict name → (rotation errors in
    degrees, centre errors in m) as arrays over σ, and the classical convergence fractions."""
    import numpy as np

    from resection import resect, resect_classical

    rng = np.random.default_rng(seed)
    names = ("direct", "classical", "direct + refinement")
    out = {k: ([], []) for k in names}
    conv = []
    for sigma in sigmas:
        errs = {k: ([], []) for k in names}
        ok = 0
        for _ in range(trials):
            image, objects, rot, centre = aerial_scene(rng)
            noisy = image + rng.normal(0, sigma, image.shape)
            direct = resect(noisy, objects, AERIAL["z"], refine_pose=False)
            refined = resect(noisy, objects, AERIAL["z"])
            c0, a0 = textbook_approximations(noisy, objects, AERIAL["z"])
            classical = resect_classical(noisy, objects, AERIAL["z"], c0, a0)
            for k, r in (("direct", direct), ("direct + refinement", refined)):
                a, d = pose_error(r.rotation, r.centre, rot, centre)
                errs[k][0].append(a)
                errs[k][1].append(d)
            if classical.converged:
                ok += 1
                a, d = pose_error(classical.rotation, classical.centre, rot, centre)
                errs["classical"][0].append(a)
                errs["classical"][1].append(d)
        conv.append(ok / trials)
        for k in names:
            out[k][0].append(float(np.sqrt(np.mean(np.square(errs[k][0])))))
            out[k][1].append(float(np.sqrt(np.mean(np.square(errs[k][1])))))
    result = {k: (np.array(a), np.array(d)) for k, (a, d) in out.items()}
    return result, np.array(conv)


def timings(trials: int, seed: int = 3, repeat: int = 3) -> dict[str, float]:
    """Best-of-``repeat`` mean time per solve (seconds) on the same noisy photographs:
    P3P alone (three points), direct (``resect(refine_pose=False)``), direct + refinement
    (``resect``), classical from textbook approximations. All in numpy (the P3P step on the
    numpy backend, like the classical method), so that the arithmetic is compared, not the
    language. Wall-clock, machine-dependent."""
    import time

    import numpy as np

    from resection import p3p, p3p_batch, resect, resect_classical

    rng = np.random.default_rng(seed)
    z = AERIAL["z"]
    problems = []
    for _ in range(trials):
        image, objects, _, _ = aerial_scene(rng)
        noisy = image + rng.normal(0, 0.005, image.shape)
        problems.append((noisy, objects, *textbook_approximations(noisy, objects, z)))
    runs = {
        "P3P (3 points)": lambda p: p3p(p[0][:3], p[1][:3], z, backend="numpy"),
        "direct": lambda p: resect(p[0], p[1], z, refine_pose=False, backend="numpy"),
        "direct + refinement": lambda p: resect(p[0], p[1], z, backend="numpy"),
        "classical": lambda p: resect_classical(p[0], p[1], z, p[2], p[3]),
    }
    out = {}
    for name, fn in runs.items():
        best = np.inf
        for _ in range(repeat):
            t0 = time.perf_counter()
            for p in problems:
                fn(p)
            best = min(best, (time.perf_counter() - t0) / trials)
        out[name] = best
    # no data-dependent iteration count: the direct solution vectorises over problems
    image3 = np.array([p[0][:3] for p in problems])
    objects3 = np.array([p[1][:3] for p in problems])
    best = np.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        p3p_batch(image3, objects3, z, backend="numpy")
        best = min(best, (time.perf_counter() - t0) / trials)
    out["P3P batched (per problem)"] = best
    return out


def opencv_resection(image, objects, z: float, guess=None):
    """Independent reference: ``cv2.solvePnP`` (``SOLVEPNP_ITERATIVE``) as a :class:`Pose`.

    Conventions (:mod:`resection.pose`): eq. 1's image frame has y up and looks along −z;
    OpenCV's camera frame has y down and +z forward, x_cam = R_c X + t, so R_c = F Rᵀ with
    F = diag(1, −1, −1) and pixels (u, v) = (x, −y) for a principal point at 0 and focal length
    z. The object frame is centred first (a translation, undone exactly) to keep OpenCV's
    internal normalisation well scaled. ``guess`` (a Pose) is passed as extrinsic guess.
    """
    import cv2
    import numpy as np

    from resection import Pose

    origin = objects.mean(axis=0)
    k = np.array([[z, 0.0, 0.0], [0.0, z, 0.0], [0.0, 0.0, 1.0]])
    pix = np.c_[image[:, 0], -image[:, 1]]
    args = {"flags": cv2.SOLVEPNP_ITERATIVE}
    if guess is not None:
        rvec, tvec = Pose(guess.rotation, guess.centre - origin).to_opencv()
        args.update(rvec=rvec.reshape(3, 1), tvec=tvec.reshape(3, 1), useExtrinsicGuess=True)
    ok, rvec, tvec = cv2.solvePnP(objects - origin, pix, k, None, **args)
    if not ok:
        raise RuntimeError("cv2.solvePnP failed")
    pose = Pose.from_opencv(rvec, tvec)
    return Pose(pose.rotation, pose.centre + origin)


def classical_batch(image, objects, z: float, centre, opk, max_iterations: int = 50):
    """The classical iteration for N photographs at once (study of throughput, §6 "faster").

    ``image`` (N, n, 2), ``objects`` (N, n, 3), ``centre`` and ``opk`` (N, 3) approximate
    values. Same kernel and stopping rule as :func:`resection.resect_classical` (corrections
    ≤ 1e-10 rad and 1e-10 × object spread), applied per photograph; photographs that stopped
    are no longer updated. Returns (centre, opk, converged, iterations) arrays.
    """
    import numpy as np

    from resection._generated.classical import collinearity

    centre, opk = np.array(centre, dtype=float), np.array(opk, dtype=float)
    n_prob = image.shape[0]
    spread = np.sqrt(np.mean(np.sum((objects - objects.mean(axis=1, keepdims=True)) ** 2, -1), 1))
    active = np.ones(n_prob, dtype=bool)
    iterations = np.zeros(n_prob, dtype=int)
    for _ in range(max_iterations):
        c, s = np.cos(opk), np.sin(opk)
        d = objects - centre[:, None, :]  # the kernel's reduced coordinates X − X0
        out = collinearity(
            d[..., 0], d[..., 1], d[..., 2], z,
            *(c[:, k, None] for k in range(3)), *(s[:, k, None] for k in range(3)),
        )  # fmt: skip
        jac = np.stack([np.broadcast_to(v, d.shape[:2]) for v in out[3:]], axis=-1)
        a = np.concatenate([jac[:, :, :6], jac[:, :, 6:]], axis=1)  # rows x1..xn, y1..yn
        rhs = np.concatenate([image[..., 0] - out[0], image[..., 1] - out[1]], axis=1)
        norm = np.einsum("pri,prj->pij", a, a)
        vec = np.einsum("pri,pr->pi", a, rhs)
        with np.errstate(all="ignore"):
            step = np.linalg.solve(norm, vec[..., None])[..., 0]
        ok = active & np.all(np.isfinite(step), axis=1)
        centre[ok] += step[ok, :3]
        opk[ok] += step[ok, 3:]
        iterations[ok] += 1
        small = (np.max(np.abs(step[:, 3:]), axis=1) <= 1e-10) & (
            np.linalg.norm(step[:, :3], axis=1) <= 1e-10 * spread
        )
        active &= ok & ~small
        if not active.any():
            break
    converged = ~active & (iterations < max_iterations)
    return centre, opk, converged, iterations


def batch_timings(count: int, seed: int = 4, repeat: int = 3) -> dict[str, float]:
    """Best-of-``repeat`` time per photograph (seconds) when ``count`` photographs are solved
    in one vectorised call each: P3P on one triple (``p3p_batch``) and the classical method
    on all 8 points from textbook approximations (:func:`classical_batch`), both in numpy (the
    numpy P3P backend). Also returns the
    classical mean iteration count and converged fraction under ``"iterations"`` and
    ``"converged"``."""
    import time

    import numpy as np

    from resection import p3p_batch

    rng = np.random.default_rng(seed)
    z = AERIAL["z"]
    scenes = [aerial_scene(rng) for _ in range(count)]
    image = np.array([s[0] for s in scenes]) + rng.normal(0, 0.005, (count, AERIAL["n"], 2))
    objects = np.array([s[1] for s in scenes])
    approx = [textbook_approximations(i, o, z) for i, o in zip(image, objects, strict=True)]
    c0 = np.array([a[0] for a in approx])
    a0 = np.array([a[1] for a in approx])
    out = {"P3P batched, one triple": np.inf, "classical batched, 8 points": np.inf}
    for _ in range(repeat):
        t0 = time.perf_counter()
        p3p_batch(image[:, :3], objects[:, :3], z, backend="numpy")
        out["P3P batched, one triple"] = min(
            out["P3P batched, one triple"], (time.perf_counter() - t0) / count
        )
        t0 = time.perf_counter()
        _, _, conv, its = classical_batch(image, objects, z, c0, a0)
        out["classical batched, 8 points"] = min(
            out["classical batched, 8 points"], (time.perf_counter() - t0) / count
        )
    out["iterations"] = float(its[conv].mean())
    out["converged"] = float(conv.mean())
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
