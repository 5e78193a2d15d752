"""Property-based tests (hypothesis) of the P3P implementations — ``resection.p3p`` (its input
checks, on the default backend: the compiled one where built), ``resection.p3p_batch`` on the
numpy backend, and the generated C export through ctypes — over the configuration space:

rotations of any angle including exactly and nearly 180° (π − 10⁻ᵏ, k = 1…16), wide and
narrow fields of view (half-angles 10⁻³ … 1.5 rad), object scales 10⁻³ … 10⁶, UTM-sized
coordinate offsets (5·10⁵, 5·10⁶), camera constants 10⁻² … 10³, principal points.

Regimes (one test per solver and regime, see :func:`problems`): ``general`` (generic
position), ``special`` (the same ranges without the jitter that keeps hypothesis's simple
values from building exactly symmetric layouts), ``narrow_fov``, ``near_collinear`` (third
object point 10⁻² … 10⁻¹² off the line of the first two, or on it), ``coplanar_rays``.

Properties, for every generated problem:

* no exception other than the documented ``ValueError`` (naming ``image_points`` or
  ``object_points``, and only for a problem that is not recoverable); the C export never
  fails (it returns 0 solutions for bad input);
* every returned pose is finite, R is a proper rotation, every λ > 0, and every returned
  solution reprojects onto the input: the angle between the observed ray (x − x0, y − y0, −z)
  and Rᵀ(X − X0) is at most 1e-9 rad, plus the input's own resolution (:func:`quantum`:
  4 ulps of the largest coordinate over that ray's length — at 5e6 one ulp is 9.3e-10);
* the true pose is among the solutions whenever the problem is recoverable.

Recoverable — by the solver's condition estimate (``Pose.condition``, i.e. the function
``resection.condition.condition``) evaluated at the TRUE pose: condition = 1/σ_min(J), J the 6×6
Jacobian of the six image tangents (x/z, y/z) with respect to (δθ, δX0/d) (rotation
increment in rad, centre increment in units of the mean ray length d). σ_min(J) = 0 exactly
on the danger cylinder and for collinear points; the first-order pose error caused by the
input's rounding is η·condition with η = :func:`resolution`. The problem is *recoverable*
when η·condition ≤ 1e-9, and then the solver must return the true pose within 1e-6
(max |ΔR|, |ΔX0|/d): three orders of magnitude of slack over the first-order prediction.
An independent stand-in, J built here from skew matrices (:func:`sigma_min`), is checked
equal to the solver's estimate and used if the solver has none.

``test_resect_exact_data`` extends the ``general`` regime to six points for
:func:`resection.resect`: residuals at the input's resolution, the true pose when the
three-point core is recoverable.

Every property is enforced in every regime. Reproducible: ``derandomize=True``, no
example database, no shrinking (a failure prints the drawn parameters), ``MAX_EXAMPLES`` per
test.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pytest
from helpers import examples, require
from hypothesis import HealthCheck, Phase, assume, given, settings
from hypothesis import strategies as st

import resection
from resection import c_export, rotations
from resection import condition as condition_module

EPS = np.finfo(float).eps
MAX_EXAMPLES = 400
REPROJECTION = 1e-9  # rad
ULPS = 4  # input resolution allowed on top of REPROJECTION (see quantum)
RECOVERABLE = 1e-9  # predicted first-order pose error
FOUND = 1e-6  # pose error allowed for the true pose when recoverable

SETTINGS = settings(
    deadline=None,
    max_examples=examples(MAX_EXAMPLES),
    derandomize=True,
    database=None,
    phases=(Phase.explicit, Phase.generate),  # no shrinking: failures print what was drawn
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much],
)
#: Fixed irrational offsets added to the drawn image directions and depths in the generic
#: regimes, so that hypothesis's favourite simple values (0, 0.5, 1, equal depths) cannot build
#: exactly symmetric configurations there; those are the ``special`` regime's job.
DIR_JITTER = 1e-2 * np.array([[np.sqrt(2), np.e], [np.pi, np.sqrt(3)], [np.sqrt(5), np.log(7)]])
DEPTH_JITTER = 1e-1 * np.array([np.sqrt(2) - 1, np.pi - 3, np.e - 2])


@dataclass(frozen=True)
class Problem:
    image: np.ndarray  # (3, 2) measured image coordinates (principal point included)
    objects: np.ndarray  # (3, 3)
    z: float
    pp: np.ndarray  # (2,)
    rotation: np.ndarray  # true R (image → object)
    centre: np.ndarray  # true X0
    label: str  # what was drawn, for failure messages


def make_problem(
    axis, angle, half_fov, dirs, depths, scale, offset, z, pp, collinear, label=""
) -> Problem:
    """Camera-frame points u_i = depth_i·scale·(t·d_i, −1) (t = tan half_fov, d_i ∈ [−1, 1]²),
    object points X_i = X0 + R u_i, image points x_i = −z u_i[:2]/u_i[2] + pp (eq. 1)."""
    r = rotations.axis_angle_to_matrix(np.asarray(axis, float), float(angle))
    xy = np.asarray(dirs, float) * np.tan(half_fov)
    u = np.column_stack([xy, -np.ones(3)]) * (np.asarray(depths, float) * scale)[:, None]
    if collinear is not None:
        # third point 40% along the segment 1–2, moved off its line by collinear·|u2 − u1|
        d = u[1] - u[0]
        off = np.cross(d, u[0] + u[1])
        u[2] = u[0] + 0.4 * d + collinear * np.linalg.norm(d) * off / np.linalg.norm(off)
    centre = np.asarray(offset, float)
    objects = centre + u @ r.T
    image = -z * u[:, :2] / u[:, 2:] + pp
    return Problem(image, objects, float(z), np.asarray(pp, float), r, centre, label)


def rays(p: Problem) -> np.ndarray:
    return np.column_stack([p.image - p.pp, np.full(3, -p.z)])


def resolution(p: Problem) -> float:
    """η: relative resolution of the input in image-tangent units — float64 spacing of the
    object coordinates (UTM offsets!) over the shortest ray, and of the image tangents."""
    u = (p.objects - p.centre) @ p.rotation
    shortest = float(np.linalg.norm(u, axis=1).min())
    tangents = float(np.abs((p.image - p.pp) / p.z).max())
    big = float(max(np.abs(p.objects).max(), np.abs(p.centre).max()))
    return 4 * EPS * (1.0 + big / shortest + tangents)


def quantum(p: Problem) -> float:
    """:data:`ULPS` units in the last place of the largest coordinate: the input's own
    resolution in object space (at UTM offsets 5e6 one ulp is 9.3e-10 m, i.e. 1e-9 rad only
    at ≥ 1 m range); divided by a ray's length it bounds the attainable reprojection angle."""
    big = float(max(np.abs(p.objects).max(), np.abs(p.centre).max()))
    return ULPS * float(np.spacing(big))


def sigma_min(p: Problem) -> float:
    """Smallest singular value of J (module docstring) at the true pose."""
    u = (p.objects - p.centre) @ p.rotation
    d = float(np.mean(np.linalg.norm(u, axis=1)))
    rows = []
    for ui in u:
        w = -ui[2]
        tangent = np.array([[1 / w, 0, ui[0] / w**2], [0, 1 / w, ui[1] / w**2]])
        rows.append(tangent @ np.hstack([rotations.skew(ui).T, -d * np.eye(3)]))
    return float(np.linalg.svd(np.vstack(rows), compute_uv=False)[-1])


#: The solver's own condition estimate (the function behind ``Pose.condition``); only compared
#: with the stand-in here, never used to decide what the solver must find.
SOLVER_CONDITION = condition_module.condition


def condition(p: Problem) -> float:
    """The condition of the TRUE pose by this file's independent stand-in 1/σ_min(J) (not the
    solver's estimate: the properties must not rest on the code they test)."""
    s = sigma_min(p)
    return 1.0 / s if s > 0 else np.inf


def recoverable(p: Problem) -> bool:
    return resolution(p) * condition(p) <= RECOVERABLE


def check_solutions(p: Problem, rotation: np.ndarray, centre: np.ndarray, what: str) -> None:
    """The properties of the module docstring for solutions (k, 3, 3), (k, 3)."""
    assert np.all(np.isfinite(rotation)) and np.all(np.isfinite(centre)), f"{what}: NaN/inf pose"
    v = rays(p)
    for r, c in zip(rotation, centre, strict=True):
        assert np.abs(r.T @ r - np.eye(3)).max() < 1e-12 and np.linalg.det(r) > 0, what
        u = (p.objects - c) @ r  # = λ v by eq. 1
        lam = -u[:, 2] / p.z
        assert np.all(lam > 0), f"{what}: a point behind the camera, λ = {lam}"
        angle = np.arctan2(np.linalg.norm(np.cross(u, v), axis=1), np.sum(u * v, axis=1))
        tol = REPROJECTION + quantum(p) / np.linalg.norm(u, axis=1)
        bad = int(np.argmax(angle - tol))
        assert angle[bad] <= tol[bad], (
            f"{what}: reprojection {angle[bad]:.3g} > {tol[bad]:.3g} rad (point {bad + 1})"
        )
    if recoverable(p):
        d = float(np.mean(np.linalg.norm(p.objects - p.centre, axis=1)))
        err = [
            max(np.abs(r - p.rotation).max(), np.linalg.norm(c - p.centre) / d)
            for r, c in zip(rotation, centre, strict=True)
        ]
        best = min(err, default=np.inf)
        assert best <= FOUND, (
            f"{what}: true pose not found (best error {best:.3g}, {len(err)} solutions, "
            f"predicted {resolution(p) / sigma_min(p):.3g})"
        )


# ------------------------------------------------------------------------------ strategies

unit = st.floats(-1.0, 1.0)
axes = st.tuples(unit, unit, unit).filter(lambda a: np.linalg.norm(a) > 0.1)
angles = st.one_of(
    st.floats(0.0, np.pi),
    st.integers(1, 16).map(lambda k: np.pi - 10.0**-k),  # nearly a half turn
    st.just(np.pi),
    st.just(0.0),
)
depths = st.tuples(*[st.floats(1.0, 3.0)] * 3)
scales = st.floats(-3.0, 6.0).map(lambda e: 10.0**e)
offsets = st.sampled_from(
    [(0.0, 0.0, 0.0), (5e5, 5e6, 100.0), (5e6, 5e6, 5e6), (-5e5, 5e5, 1e3), (1.0, -2.0, 3.0)]
)
camera_constants = st.floats(-2.0, 3.0).map(lambda e: 10.0**e)
principal_points = st.one_of(
    st.just((0.0, 0.0)),
    st.tuples(unit, unit, st.floats(-3.0, 2.0)).map(
        lambda t: (t[0] * 10 ** t[2], t[1] * 10 ** t[2])
    ),
)


def _spread_out(d) -> bool:
    """Image directions distinct and not collinear (image-triangle area ≥ 1e-2 × longest²)."""
    d = np.asarray(d)
    sides = [np.linalg.norm(d[i] - d[j]) for i, j in ((0, 1), (1, 2), (0, 2))]
    e1, e2 = d[1] - d[0], d[2] - d[0]
    return min(sides) > 0.05 and abs(e1[0] * e2[1] - e1[1] * e2[0]) >= 1e-2 * max(sides) ** 2


directions = st.lists(st.tuples(unit, unit), min_size=3, max_size=3)


@st.composite
def problems(draw, regime: str) -> Problem:
    """``general``: fields of view 0.1–1.5 rad, image points spread out (see _spread_out),
    object points in general position (generic: :data:`DIR_JITTER`, :data:`DEPTH_JITTER`);
    ``special``: the same without the jitter (exactly symmetric configurations such as a
    vertical view of points at equal depth); generic and ill-conditioned: ``narrow_fov``
    (half-angles 10⁻³, 10⁻², 0.05 rad), ``near_collinear`` (object points 10⁻²…10⁻¹² off
    the line of the first two, or on it), ``coplanar_rays`` (collinear image points)."""
    kind = {"narrow_fov": "fov", "near_collinear": "line", "coplanar_rays": "rays"}.get(
        regime, "general"
    )
    fov = draw(st.floats(0.1, 1.5) if kind != "fov" else st.sampled_from([1e-3, 1e-2, 0.05]))
    jitter = regime != "special"
    dirs = draw(directions.map(lambda d: np.asarray(d) + DIR_JITTER * jitter).filter(_spread_out))
    collinear = None
    if kind == "line":
        collinear = draw(st.sampled_from([1e-2, 1e-4, 1e-6, 1e-8, 1e-10, 1e-12, 0.0]))
    if kind == "rays":  # third image point on the line of the first two
        t = draw(st.floats(-1.0, 2.0).filter(lambda t: min(abs(t), abs(t - 1)) > 0.1))
        d0, d1 = np.asarray(dirs[0]), np.asarray(dirs[1])
        dirs = [tuple(d0), tuple(d1), tuple(d0 + t * (d1 - d0))]
    args = dict(
        axis=draw(axes),
        angle=draw(angles),
        half_fov=fov,
        dirs=dirs,
        depths=np.asarray(draw(depths)) + DEPTH_JITTER * jitter,
        scale=draw(scales),
        offset=draw(offsets),
        z=draw(camera_constants),
        pp=np.array(draw(principal_points)),
        collinear=collinear,
    )
    exact = {
        k: np.asarray(v).tolist() if isinstance(v, np.ndarray | list) else v
        for k, v in args.items()
    }
    return make_problem(**args, label=repr(exact))  # full precision: reproducible by hand


# ---------------------------------------------------------------------------------- tests


def run_p3p(p: Problem) -> None:
    try:
        poses = resection.p3p(p.image, p.objects, p.z, p.pp)
    except ValueError as exc:
        assert str(exc).startswith(("image_points: ", "object_points: ")), str(exc)
        assert not recoverable(p), f"refused a recoverable problem: {exc}"
        return
    rotation = np.array([q.rotation for q in poses]).reshape(-1, 3, 3)
    centre = np.array([q.centre for q in poses]).reshape(-1, 3)
    check_solutions(p, rotation, centre, "p3p")
    for q in poses:
        assert len(q.scales) == 3 and np.all(np.isfinite(q.scales)) and min(q.scales) > 0
        assert q.condition > 0 and not np.isnan(q.condition)


def run_batch(p: Problem) -> None:
    res = resection.p3p_batch(p.image[None], p.objects[None], p.z, p.pp, backend="numpy")
    assert np.all(np.isfinite(res.rotation)) and np.all(np.isfinite(res.centre))
    assert np.all(np.isfinite(res.scales))
    valid = res.valid[0]
    assert np.all(valid[:-1] | ~valid[1:]), "valid solutions must come first"
    check_solutions(p, res.rotation[0][valid], res.centre[0][valid], "p3p_batch")


@pytest.fixture(scope="module")
def c_solve(tmp_path_factory: pytest.TempPathFactory):
    require("compiler")
    return c_export.load(c_export.build(tmp_path_factory.mktemp("c_properties")))


def run_c(solve, p: Problem) -> None:
    rotation, centre = solve(p.image - p.pp, p.objects, p.z)
    check_solutions(p, rotation, centre, "C export")


REGIMES = ["general", "special", "narrow_fov", "near_collinear", "coplanar_rays"]


@pytest.mark.parametrize("regime", REGIMES)
@SETTINGS
@given(data=st.data())
@pytest.mark.slow
def test_p3p(regime: str, data) -> None:
    run_p3p(data.draw(problems(regime), label="problem"))


@pytest.mark.parametrize("regime", REGIMES)
@SETTINGS
@given(data=st.data())
@pytest.mark.slow
def test_p3p_batch(regime: str, data) -> None:
    run_batch(data.draw(problems(regime), label="problem"))


@pytest.mark.parametrize("regime", REGIMES)
@SETTINGS
@given(data=st.data())
@pytest.mark.slow
def test_c_export(c_solve, regime: str, data) -> None:
    run_c(c_solve, data.draw(problems(regime), label="problem"))


# ------------------------------------------------------ n-point resection on exact data


@st.composite
def n_point_problems(draw) -> tuple[Problem, np.ndarray, np.ndarray]:
    """Six points in generic position (as ``general``), exact image coordinates."""
    n = 6
    p = draw(problems("general"))
    more = draw(
        st.lists(st.tuples(unit, unit, st.floats(1.0, 3.0)), min_size=n - 3, max_size=n - 3)
    )
    u3 = (p.objects - p.centre) @ p.rotation
    scale = float(np.mean(-u3[:, 2]))
    t = float(np.max(np.abs(u3[:, :2] / u3[:, 2:])))
    extra = (
        np.array([[a * t, b * t, -1.0] for a, b, _ in more])
        * (np.array([d for *_, d in more]) * scale)[:, None]
    )
    u = np.vstack([u3, extra])
    objects = p.centre + u @ p.rotation.T
    image = -p.z * u[:, :2] / u[:, 2:] + p.pp
    return p, image, objects


@settings(SETTINGS, max_examples=examples(150))
@given(n_point_problems())
@pytest.mark.slow
def test_resect_exact_data(case) -> None:
    """resect on exact data: every point reprojects (residual ≤ 1e-9 z + input resolution), the
    true pose is returned when the three-point core problem is recoverable, or ValueError."""
    p, image, objects = case
    try:
        res = resection.resect(image, objects, p.z, p.pp)
    except ValueError as exc:
        assert str(exc).split(":")[0] in ("image_points", "object_points"), str(exc)
        return
    assert np.all(np.isfinite(res.rotation)) and np.all(np.isfinite(res.centre))
    u = (objects - res.centre) @ res.rotation
    assert np.all(-u[:, 2] > 0)
    ranges = np.linalg.norm(u, axis=1)
    tol = p.z * (REPROJECTION + quantum(p) / ranges) * (1 + np.abs(image - p.pp).max() / p.z) ** 2
    assert np.all(np.abs(res.residuals) <= tol[:, None]), (np.abs(res.residuals).max(), tol.min())
    if recoverable(p):
        d = float(np.mean(ranges))
        err = max(
            np.abs(res.rotation - p.rotation).max(), np.linalg.norm(res.centre - p.centre) / d
        )
        assert err <= FOUND, err


@settings(SETTINGS, max_examples=examples(200))
@given(problems("general"))
@pytest.mark.slow
def test_solver_condition_equals_the_stand_in(p: Problem) -> None:
    """The solver's estimate and this file's independent stand-in (1/σ_min(J), J built from
    the skew matrices here, not from the generated kernel) agree at the true pose, and each
    returned solution's ``Pose.condition`` is the estimate at that solution."""
    s = sigma_min(p)
    assume(s >= 1e-6)  # near-singular J: both are large, agreement only to rounding of σ_min
    solver = SOLVER_CONDITION(p.rotation, p.centre, p.objects, p.z)
    assert solver * s == pytest.approx(1.0, rel=1e-6)
    for q in resection.p3p(p.image, p.objects, p.z, p.pp):
        assert q.condition == pytest.approx(
            SOLVER_CONDITION(q.rotation, q.centre, p.objects, p.z), rel=1e-9
        )


@pytest.mark.parametrize("backend", ["numpy", "compiled"])
@pytest.mark.parametrize(
    ("axis", "z"),
    [
        ((0.9474350256943511, 1e-09, 0.9474350256943511), 60.22359668427874),
        ((1.0, 1.0, 1.0), 0.6431540303744459),
    ],
)
def test_equal_depths_twin_solutions(backend: str, axis: tuple, z: float) -> None:
    """Two special-regime draws (equal depths; one image point 1e-148 off an axis): two
    solutions 5e-4 apart share the eliminant's double root v = 1, and Newton from both twin
    starts reached the same one; which was missed depended on rounding (a centroid formed
    with × 1/3 or / 3 lost one case or the other, on both backends). Found since the second-root
    start along the null direction of J (``_second_root``, ``rp3p_second_root``)."""
    if backend == "compiled":
        require("compiled")
    p = make_problem(
        axis=axis,
        angle=0.9681615829470704,
        half_fov=1.4814177502929746,
        dirs=[
            [-0.19168500447753956, 0.3362267184229266],
            [-1e-05, 1e-150],
            [0.9474350256943511, 1e-09],
        ],
        depths=[1.0, 1.0, 1.0],
        scale=270.2427118131282,
        offset=(0.0, 0.0, 0.0),
        z=z,
        pp=[0.0, 0.0],
        collinear=None,
    )
    assert recoverable(p)
    poses = resection.p3p(p.image, p.objects, p.z, p.pp, backend=backend)
    check_solutions(
        p, np.array([q.rotation for q in poses]), np.array([q.centre for q in poses]), backend
    )


# ------------------------------------------------- the properties can fail (not vacuous)


def test_stand_in_condition_flags_the_danger_cylinder_and_collinearity() -> None:
    base = dict(
        axis=(0.2, -0.4, 1.0),
        angle=0.7,
        half_fov=0.5,
        dirs=[(0.5, 0.1), (-0.6, 0.3), (0.1, -0.7)],
        depths=(1.0, 1.3, 1.7),
        scale=10.0,
        offset=(0.0, 0.0, 0.0),
        z=1.0,
        pp=np.zeros(2),
        collinear=None,
    )
    good = make_problem(**base)
    assert recoverable(good) and sigma_min(good) > 1e-2
    assert not recoverable(make_problem(**{**base, "collinear": 1e-10}))
    # centre on the danger cylinder: object points on a circle of radius 1 in the plane Z = 0,
    # centre above the circle itself (X0 = (1, 0, h)) — J is singular there
    t = np.array([0.3, 2.1, 4.0])
    objects = np.column_stack([np.cos(t), np.sin(t), np.zeros(3)])
    centre = np.array([1.0, 0.0, 3.0])
    r = rotations.axis_angle_to_matrix([1.0, 0.0, 0.0], 0.0)
    u = (objects - centre) @ r
    on = Problem(-u[:, :2] / u[:, 2:], objects, 1.0, np.zeros(2), r, centre, "danger")
    assert sigma_min(on) < 1e-12 and not recoverable(on)


def test_check_rejects_a_wrong_pose() -> None:
    p = make_problem(
        (0.0, 0.0, 1.0), 0.3, 0.5, [(0.5, 0.1), (-0.6, 0.3), (0.1, -0.7)], (1.0, 1.3, 1.7),
        10.0, (0.0, 0.0, 0.0), 1.0, np.zeros(2), None,
    )  # fmt: skip
    check_solutions(p, p.rotation[None], p.centre[None], "truth")
    with pytest.raises(AssertionError, match="reprojection"):
        check_solutions(p, p.rotation[None], p.centre[None] + 1e-6, "shifted")
    with pytest.raises(AssertionError, match="true pose not found"):
        check_solutions(p, np.zeros((0, 3, 3)), np.zeros((0, 3)), "empty")
