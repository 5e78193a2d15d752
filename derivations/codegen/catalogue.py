"""The kernel catalogue: every generated stage, in the order it is emitted, each citing the
derived object its expressions come from (see the table in :mod:`derivations.codegen`)."""

from __future__ import annotations

from functools import cache

from derivations import alignment, difference_form
from derivations import symbols as s
from derivations.cayley import rotation_matrix as cayley_rotation_matrix
from derivations.codegen import pose_stages as ps
from derivations.codegen import scale_stages as ss
from derivations.codegen.kernel import Kernel
from derivations.codegen.names import (
    GRAM_INPUTS,
    I3,
    LAMBDAS,
    NM,
    NV,
    PAIR_NAMES,
    SIDE_INPUTS,
    clean,
    data_inputs,
)


def _scale_kernels() -> tuple[Kernel, ...]:
    """The eq. 12 stages: Gram system, eliminant, back-substitution, residual, fallback,
    Newton step and Jacobian."""
    values, _ = ss.scale_system()
    elim = ss.elimination()
    system, step = ss.newton_step()
    jac = ss.scale_jacobian()
    side_system, side_step = ss.side_newton_step()
    side_jac = difference_form.jacobian()
    side = tuple(SIDE_INPUTS)
    data = tuple(data_inputs())
    gd = tuple(GRAM_INPUTS)
    lam = tuple(LAMBDAS)
    return (
        Kernel(
            "scale_system",
            "Gram entries g_ij = v_i·v_j and squared distances d_ij of eq. 12",
            "eq. 12 (derivations.scale_factors.scale_factor_system), eq. 7",
            data,
            tuple((clean(k), values[k]) for k in gd),
        ),
        Kernel(
            "eliminant",
            "coefficients e4..e0 of the eliminant quartic in " + ss.root_name(),
            f"eq. 12 eliminated ({elim.source})",
            gd,
            tuple((f"e{4 - k}", c) for k, c in enumerate(elim.coefficients)),
        ),
        Kernel(
            "back_substitution",
            "lambda1, lambda2, lambda3 from a root " + ss.root_name() + " of the eliminant",
            f"eq. 12 ({elim.source})",
            (*gd, ss.root_symbol()),
            tuple((f"lam{i}", e) for i, e in zip(I3, elim.back_substitution, strict=True)),
        ),
        Kernel(
            "scale_residual",
            "residual F of eq. 12 (convergence and validity check)",
            "eq. 12 (derivations.scale_factors.scale_factor_system)",
            (*gd, *lam),
            tuple((f"f{p}", e) for p, e in zip(PAIR_NAMES, system, strict=True)),
            in_c=False,
        ),
        Kernel(
            "fallback_scale",
            f"lambda{ss.fallback_index() + 1} = mid +- sqrt(rad2) from lambda1 by eq. 12 "
            f"for the pair {'(1, 2)' if ss.fallback_index() == 1 else '(3, 1)'}",
            "eq. 12 (derivations.scale_factors.scale_factor_system), solved for "
            f"lambda{ss.fallback_index() + 1}",
            (*gd, lam[0]),
            tuple(zip(("mid", "rad2"), ss.fallback_scale(), strict=True)),
        ),
        Kernel(
            "newton_step",
            "Newton step J^-1 F on eq. 12, J = dF/dlambda",
            "eq. 12 and its Jacobian (sympy.Matrix.jacobian, adjugate)",
            (*gd, *lam),
            tuple((f"dlam{i}", e) for i, e in zip(I3, step, strict=True)),
            in_c=False,
        ),
        Kernel(
            "scale_jacobian",
            "J = dF/dlambda of eq. 12, row-major (rows F12, F23, F31)",
            "eq. 12 and its Jacobian (sympy.Matrix.jacobian)",
            (*gd, *lam),
            tuple((f"j{r + 1}{c + 1}", jac[r, c]) for r in range(3) for c in range(3)),
            in_c=False,
        ),
        Kernel(
            "side_residual",
            "residual F of eq. 12 as |lambda_i v_i - lambda_j v_j|^2 - D_ij (eq. 11's form)",
            "eq. 12 in eq. 11's form (derivations.difference_form.residual)",
            side + lam,
            tuple((f"f{p}", e) for p, e in zip(PAIR_NAMES, side_system, strict=True)),
        ),
        Kernel(
            "side_newton_step",
            "Newton step J^-1 F on eq. 12 in eq. 11's form, J = dF/dlambda",
            "eq. 12 in eq. 11's form (derivations.difference_form) and its Jacobian (adjugate)",
            side + lam,
            tuple((f"dlam{i}", e) for i, e in zip(I3, side_step, strict=True)),
        ),
        Kernel(
            "side_jacobian",
            "J = dF/dlambda of eq. 12 in eq. 11's form, row-major (rows F12, F23, F31)",
            "eq. 12 in eq. 11's form (derivations.difference_form.jacobian)",
            side + lam,
            tuple((f"j{r + 1}{c + 1}", side_jac[r, c]) for r in range(3) for c in range(3)),
        ),
    )


def _pose_kernels() -> tuple[Kernel, ...]:
    """The rotation and centre by the alignment of eq. 6 (the C solver's route)."""
    if not (all(alignment.proof().values()) and alignment.model_check()):
        raise RuntimeError("derivations.alignment: its proof or its model check fails")
    dual, align_r = alignment.dual_basis(), alignment.rotation()
    ortho_steps, ortho, defect = ps.orthonormalisation()
    data = tuple(data_inputs())
    lam = tuple(LAMBDAS)
    return (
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
            "orthonormalisation",
            "One Newton-Schulz step R - E R / 2, E = R R^T - I, and its defect sum |E_ij|, i <= j",
            "eq. 6 aligned, R orthogonal to rounding (derivations.alignment.orthonormalisation)",
            tuple(alignment.ROT),
            (
                *((f"r{m_ + 1}{n_ + 1}", ortho[m_, n_]) for m_ in range(3) for n_ in range(3)),
                ("defect", defect),
            ),
            steps=ortho_steps,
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
    )


def _cayley_kernels() -> tuple[Kernel, ...]:
    """The paper's route of eqs. 13-15, 2-3 and 16 (numpy only)."""
    n, m = ps.normal_equations()
    rot = cayley_rotation_matrix()
    data = tuple(data_inputs())
    lam = tuple(LAMBDAS)
    pose_in = tuple(
        [*s.CAYLEY, *lam]
        + [v for i in I3 for v in (s.X[i], s.Y[i], s.Z[i])]
        + [v for i in I3 for v in (s.x[i], s.y[i])]
        + [s.z]
    )
    return (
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
            tuple(zip(("a", "b", "c", "det"), ps.cayley_solve(), strict=True)),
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
                for name, e in zip(("X0", "Y0", "Z0"), ps.projection_centre(i), strict=True)
            ),
            in_c=False,
        ),
    )


@cache
def kernels() -> tuple[Kernel, ...]:
    """Every kernel, in the order of the generated files."""
    return (*_scale_kernels(), *_pose_kernels(), *_cayley_kernels())


def c_kernels() -> tuple[Kernel, ...]:
    """The kernels emitted into the C export (the numpy-only Cayley route left out)."""
    return tuple(k for k in kernels() if k.in_c)
