"""Code generator: writes ``src/resection/_generated/`` from the derivation.

Every formula the solver evaluates is taken from a derived sympy object, reduced by
common-subexpression elimination (``sympy.cse``, temporaries ``_tmpN``) and printed twice:

* ``src/resection/_generated/kernels.py`` — numpy, each input an array with a leading batch
  dimension (any shape that broadcasts), so one call evaluates a stage for N problems;
* ``src/resection/_generated/c/resection_p3p.{h,c}`` — C99: the hand-written driver
  ``derivations/codegen/c/resection_p3p_driver.c`` (real C, compiled on its own in the
  tests) with the kernels (those it calls) as ``static`` functions, their input/output
  layouts as named offsets, and the shared constants in place of its
  ``#include "resection_p3p_kernels.h"`` (no allocation, no globals);
* ``src/resection/_generated/constants.py`` — the tolerances both drivers share
  (:mod:`~derivations.codegen.constants`), which C gets as ``RP3P_`` ``#define``\\ s;
* ``src/resection/_generated/build.py`` — paths and compiler flags of the C export;
* ``src/resection/_generated/classical.py`` — the collinearity kernel
  (:mod:`~derivations.codegen.classical`).

The stages (kernels, :func:`~derivations.codegen.catalogue.kernels`), each citing where its
expressions come from (a test keeps this table equal to the catalogue):

=========================  =================================================================
``scale_system``           Gram entries g_ij = v_i·v_j and squared distances d_ij of derived
                           eq. 12 (``elimination.systems.gram_values``, proved to reproduce
                           eq. 12 by ``gram_matches_eq12``)
``eliminant``              Grunert's quartic in v = λ3/λ1 (``elimination.grunert``; see
                           :data:`ELIMINANT` for the measured comparison with the canonical
                           eliminant in λ1²)
``back_substitution``      λ1 (from the route's link), λ2 = u(v) λ1, λ3 = v λ1
``scale_residual``         the residual of eq. 12 in Gram form — numpy only (notebook 06)
``fallback_scale``         λ2 from λ1 by eq. 12 for (1, 2), where u(v) is singular
``newton_step``            J⁻¹F on eq. 12 in Gram form (sympy ``jacobian``, adjugate) — numpy
                           only (notebook 06)
``scale_jacobian``         J = ∂F/∂λ of eq. 12 in Gram form — numpy only
``side_residual``          the residual of eq. 12 in eq. 11's form, |λ_i Δv_ij + (λ_i − λ_j)
                           v_j|² − D_ij (``difference_form.residual``): accurate for nearly
                           parallel rays; convergence and validity
``side_newton_step``       J⁻¹F on eq. 12 in eq. 11's form (adjugate)
``side_jacobian``          J = ∂F/∂λ in eq. 11's form: the null directions of the second-root
                           start and the same-root test
``object_dual_basis``      B⁻¹ for B = [D1 D2 D1×D2] of two object sides of eq. 7
                           (``alignment.dual_basis``), once per problem
``alignment``              R = Σ_k m_k d_kᵀ from eq. 6 for known λ (``alignment.rotation``)
``orthonormalisation``     one Newton–Schulz step R − E R / 2, E = R Rᵀ − I, and the defect
                           Σ_{i≤j} |E_ij| (checked equal to ``alignment.orthonormalisation``)
``mean_centre``            X0 = X̄ − R p̄, eq. 16 averaged (``alignment.centre``)
``point_centres``          X0_i = X_i − λ_i R v_i, eq. 16 per point
                           (``alignment.point_centres``), the triad's backward error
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
generated (numpy only, option ``rotation="cayley"``) and tested against the alignment; on
exact data its normal equations lose nothing to the residual, their condition number is
κ(A)², and κ(A) is bounded once the 180° remedy keeps the rotation angle ≤ 120°.

The generic numerics (quartic roots, the Newton loop on eq. 12, the orthogonality test and the
triad fallback, the 180° remedy of the Cayley route, validity checks) are hand-written: in
``src/resection/p3p.py`` and ``quartic.py`` for numpy, and in the C driver :data:`C_DRIVER`.
Kernels marked numpy only (``Kernel.in_c`` false) are not emitted into C.

The package, one job per module: :mod:`~.names` (printable symbols), :mod:`~.scale_stages` and
:mod:`~.pose_stages` (the derived expressions, with their exactness checks), :mod:`~.kernel`
(the spec and CSE), :mod:`~.catalogue`, :mod:`~.printers`, :mod:`~.banner` (the one banner of
every generated file), :mod:`~.constants`, :mod:`~.numpy_backend`, :mod:`~.c_backend`,
:mod:`~.build`, :mod:`~.classical`, :mod:`~.counts` and :mod:`~.files`.

Output is byte-identical on every run: fixed kernel order, fixed input order, sympy's canonical
CSE order, no timestamps. ``generate(update=False)`` only compares.
"""

from __future__ import annotations

from derivations.codegen import classical
from derivations.codegen.c_backend import DRIVER as C_DRIVER
from derivations.codegen.c_backend import c_header, c_kernels_header, c_source, layout
from derivations.codegen.catalogue import c_kernels, kernels
from derivations.codegen.counts import operation_counts
from derivations.codegen.files import generate, outputs
from derivations.codegen.kernel import Kernel
from derivations.codegen.names import DIST, GENERATED, GRAM, GRAM_INPUTS, LAMBDAS, ROOT, T, V
from derivations.codegen.numpy_backend import constants_source, numpy_source
from derivations.codegen.pose_stages import (
    cayley_solve,
    normal_equations,
    orthonormalisation,
    projection_centre,
)
from derivations.codegen.scale_stages import (
    ELIMINANT,
    Elimination,
    _grunert_elimination,
    _imported_elimination,
    elimination,
    fallback_index,
    fallback_scale,
    newton_step,
    scale_jacobian,
    scale_system,
)

__all__ = [
    "C_DRIVER",
    "DIST",
    "ELIMINANT",
    "GENERATED",
    "GRAM",
    "GRAM_INPUTS",
    "LAMBDAS",
    "ROOT",
    "Elimination",
    "Kernel",
    "T",
    "V",
    "_grunert_elimination",
    "_imported_elimination",
    "c_header",
    "c_kernels",
    "c_kernels_header",
    "c_source",
    "cayley_solve",
    "classical",
    "constants_source",
    "elimination",
    "fallback_index",
    "fallback_scale",
    "generate",
    "kernels",
    "layout",
    "newton_step",
    "normal_equations",
    "numpy_source",
    "operation_counts",
    "orthonormalisation",
    "outputs",
    "projection_centre",
    "scale_jacobian",
    "scale_system",
]
