"""Section 6 of the paper measured: numeric studies of the classical space resection against
the direct solution on synthetic aerial photographs (notebook 07, tests).

The classical method (:func:`resection.resect_classical`, collinearity equations linearised in
ω-φ-κ and iterated) from textbook approximate values, against the direct P3P start
(:func:`resection.resect`, with and without least-squares refinement): convergence basin,
iteration counts, accuracy under image noise, timings. ``cv2.solvePnP`` serves as an
independent reference (:func:`opencv_resection`).
"""

from __future__ import annotations

import time

import numpy as np

from resection import reproducible
from resection._generated.classical import collinearity
from resection.classical import (
    ANGLE_TOLERANCE,
    CENTRE_TOLERANCE,
    DIVERGENCE,
    MAX_ITERATIONS,
    resect_classical,
)
from resection.n_point import resect
from resection.pose import Pose
from resection.solver import p3p, p3p_batch

#: Synthetic near-vertical aerial photograph: camera constant (mm), half image format (mm),
#: flying height above the mean ground (m), relief (m), number of control points.
AERIAL = {"z": 153.0, "half_format": 100.0, "height": 1500.0, "relief": 150.0, "n": 8}


def aerial_scene(rng, tilt_deg: float = 3.0, **overrides):
    """(image (n, 2) mm, objects (n, 3) m, R, X0) of a random near-vertical photograph.

    ω, φ uniform in ±``tilt_deg``, κ uniform in (−180°, 180°]; image points uniform over the
    format, ground heights uniform in ±relief/2; object points from eq. 1 forward. Built in
    :mod:`resection.reproducible` arithmetic: the same bits on every CPU.
    """
    p = {**AERIAL, **overrides}
    n, z = int(p["n"]), p["z"]
    tilt = np.radians(tilt_deg)
    opk = np.array([rng.uniform(-tilt, tilt), rng.uniform(-tilt, tilt), rng.uniform(-np.pi, np.pi)])
    rot = reproducible.opk_to_matrix(*opk)
    centre = np.array([rng.uniform(-1e3, 1e3), rng.uniform(-1e3, 1e3), p["height"]])
    image = rng.uniform(-p["half_format"], p["half_format"], (n, 2))
    rays = reproducible.matmul(np.c_[image, np.full(n, -z)], rot.T)
    heights = rng.uniform(-p["relief"] / 2, p["relief"] / 2, n)
    lam = (heights - centre[2]) / rays[:, 2]  # intersect each ray with its ground height
    objects = centre + lam[:, None] * rays
    return image, objects, rot, centre


def textbook_approximations(image, objects, z: float):
    """Approximate values as the textbooks form them (vertical photo): ω = φ = 0, κ from the
    direction of the first image line against its ground line, X0, Y0 at the centroid of the
    control points, Z0 = mean height + photo scale × z (scale from that line)."""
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
    s = np.linalg.norm(rotation - true_rotation) / (2 * np.sqrt(2))
    angle = 2 * np.arcsin(np.clip(s, 0.0, 1.0))
    return float(np.degrees(angle)), float(np.linalg.norm(centre - true_centre))


def convergence_basin(errors_deg, trials: int, seed: int = 0, centre_error: float = 0.0):
    """Fraction of classical solves that converge *to the true pose*, per initial error.

    For each error e (degrees) and trial: a random photograph (:func:`aerial_scene`, noise
    free), initial rotation R_true · (rotation by e about a random axis), initial centre the
    true one moved by ``centre_error`` × flying height in a random direction. Success: the
    classical method (:func:`classical_batch`) reports convergence *and* lands within 1e-6° and
    1e-6 m of the truth. Returns dict with ``converged`` (fraction), ``wrong`` (fraction
    reporting convergence to another pose), ``iterations`` (mean over successes, NaN if none),
    per error.

    Near the edge of the basin, where starts converge or not in a fractal pattern, one bit of
    one iterate decides a trial, so everything here runs in :mod:`resection.reproducible`
    arithmetic: the fractions are the same on every CPU.
    """
    rng = np.random.default_rng(seed)
    z = AERIAL["z"]
    # ‖R − R_true‖_F = 2√2 sin(θ/2) for the angle θ between them
    rotation_tolerance = 2.0 * np.sqrt(2.0) * reproducible.sincos(np.radians(1e-6) / 2)[0]
    out = {"converged": [], "wrong": [], "iterations": []}
    for e in errors_deg:
        scenes = [aerial_scene(rng) for _ in range(trials)]
        image, objects, rot, centre = (np.array([s[k] for s in scenes]) for k in range(4))
        turn = reproducible.axis_angle_to_matrix(
            reproducible.random_directions(rng, trials), np.radians(e)
        )
        start_opk = reproducible.matrix_to_opk(reproducible.matmul(rot, turn))
        offset = centre_error * AERIAL["height"] * reproducible.random_directions(rng, trials)
        end_centre, end_opk, converged, iterations = classical_batch(
            image, objects, z, centre + offset, start_opk
        )
        end_rot = reproducible.opk_to_matrix(*end_opk.T)
        close = (reproducible.norm((end_rot - rot).reshape(trials, 9)) < rotation_tolerance) & (
            reproducible.norm(end_centre - centre) < 1e-6
        )
        out["converged"].append(np.count_nonzero(converged & close) / trials)
        out["wrong"].append(np.count_nonzero(converged & ~close) / trials)
        its = iterations[converged & close]
        out["iterations"].append(float(np.mean(its)) if its.size else float("nan"))
    return {k: np.array(v) for k, v in out.items()}


def iteration_counts(trials: int, seed: int = 1, sigma: float = 0.005):
    """Iterations of the classical method from textbook approximations and of the refinement
    after the direct start, on noisy photographs (σ in mm). Returns dict of arrays
    (``classical``, ``refinement``) and the fraction of classical solves that converged."""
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
    import cv2  # (an optional peer: imported only here)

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


def classical_batch(image, objects, z: float, centre, opk, max_iterations: int = MAX_ITERATIONS):
    """The classical iteration for N photographs at once (§6: its basin and its throughput).

    ``image`` (N, n, 2), ``objects`` (N, n, 3), ``centre`` and ``opk`` (N, 3) approximate
    values. The kernel and stopping rule of :func:`resection.resect_classical`, applied per
    photograph: converged when the corrections are ≤ 1e-10 rad and ≤ 1e-10 × the object spread;
    not converged when ``max_iterations`` steps pass, a step is not finite, the centre runs
    away (farther than :data:`~resection.classical.DIVERGENCE` × the spread from the object
    centroid) or the last pose has a point behind the camera. Photographs that stopped are no
    longer updated. The normal equations are solved column-equilibrated, the textbook way, in
    :mod:`resection.reproducible` arithmetic, so that every iterate has the same bits on every
    CPU. Returns (centre, opk, converged, iterations) arrays.
    """
    centre, opk = np.array(centre, dtype=float), np.array(opk, dtype=float)
    n_prob = image.shape[0]
    centroid = _mean_over_points(objects)
    spread = np.sqrt(_mean_over_points(reproducible.norm(objects - centroid[:, None, :]) ** 2))
    active = np.ones(n_prob, dtype=bool)
    converged = np.zeros(n_prob, dtype=bool)
    iterations = np.zeros(n_prob, dtype=int)
    for _ in range(max_iterations):
        xy, jac, _ = _collinearity_batch(objects, centre, opk, z)
        rhs = (image - xy).transpose(0, 2, 1).reshape(n_prob, -1)  # x₁…xₙ, y₁…yₙ as the rows
        step = reproducible.solve_least_squares(jac, rhs)
        ok = active & np.all(np.isfinite(step), axis=1)
        centre[ok] += step[ok, :3]
        opk[ok] += step[ok, 3:]
        iterations[ok] += 1
        away = reproducible.norm(centre - centroid) > DIVERGENCE * spread
        small = (np.max(np.abs(step[:, 3:]), axis=1) <= ANGLE_TOLERANCE) & (
            reproducible.norm(step[:, :3]) <= CENTRE_TOLERANCE * spread
        )
        converged |= ok & ~away & small
        active &= ok & ~away & ~small
        if not active.any():
            break
    _, _, lam = _collinearity_batch(objects, centre, opk, z)
    converged &= np.all(lam > 0, axis=1)
    return centre, opk, converged, iterations


def _mean_over_points(values):
    """Mean over axis 1 of (N, n, ...) values, summed in point order."""
    total = values[:, 0]
    for k in range(1, values.shape[1]):
        total = total + values[:, k]
    return total / values.shape[1]


def _collinearity_batch(objects, centre, opk, z: float):
    """Computed image coordinates (N, n, 2), design matrix (N, 2n, 6) with rows x₁…xₙ,
    y₁…yₙ, and scale factors λ (N, n) at N poses: the generated kernel of
    :func:`resection.classical.collinearity`, its sines and cosines reproducible."""
    s, c = reproducible.sincos(opk)
    d = objects - centre[:, None, :]  # the kernel's reduced coordinates X − X0
    with np.errstate(all="ignore"):
        out = collinearity(
            d[..., 0], d[..., 1], d[..., 2], z,
            *(c[:, k, None] for k in range(3)), *(s[:, k, None] for k in range(3)),
        )  # fmt: skip
    shape = d.shape[:2]
    jac = np.stack([np.broadcast_to(v, shape) for v in out[3:]], axis=-1)
    xy = np.stack([np.broadcast_to(out[0], shape), np.broadcast_to(out[1], shape)], axis=-1)
    return (
        xy,
        np.concatenate([jac[:, :, :6], jac[:, :, 6:]], axis=1),
        np.broadcast_to(out[2], shape),
    )


def batch_timings(count: int, seed: int = 4, repeat: int = 3) -> dict[str, float]:
    """Best-of-``repeat`` time per photograph (seconds) when ``count`` photographs are solved
    in one vectorised call each: P3P on one triple (``p3p_batch``) and the classical method
    on all 8 points from textbook approximations (:func:`classical_batch`), both in numpy (the
    numpy P3P backend). Also returns the
    classical mean iteration count and converged fraction under ``"iterations"`` and
    ``"converged"``."""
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
