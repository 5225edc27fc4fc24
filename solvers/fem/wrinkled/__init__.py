"""Wrinkled state (0 < ε < ε_c) of the ``fem`` solver: a certified local minimum of the FvK enthalpy.

Model (Xin & Davidovitch, Part II, Sec. II, Eqs. 1–3; Secs. III and V): the Föppl–von Kármán plate of
``solvers.fem.fvk`` — small-strain membrane ε_ij = ½(∂_i u_j + ∂_j u_i) + ½ ∂_iζ ∂_jζ with plane-stress
Hooke's law, Kirchhoff bending with B = ε T̃ (units Y W²), rigid grips pulled by T (enthalpy
U = E − 2 T a, load control) or u_x(±L̃/2) = ±T̃L̃/2 (displacement control); clamps u_y = ζ = ∂ₓζ = 0 at
x = ±L̃/2, long edges free.  All of u_x, u_y, ζ are bicubic Bogner–Fox–Schmit fields on one tensor mesh,
graded towards the clamps along x and uniform across the width (``WRINKLE_Y_SHARE``).

Symmetry and branches.  The problem is invariant under x ↦ −x and y ↦ −y.  The solve is done on the
quadrant in a symmetry class: ζ even in x (the wrinkles of Part II, Sec. V, run along the whole length
without a nodal line at x = 0), and ζ even **or** odd in y (``Y_PARITIES``; which one the minimum has
is not known in advance: the number of wrinkles across the width decides it).  Each class is solved,
each gives a ``Branch``; the lower-energy one is returned.  Whatever class was solved, the returned
state is certified in the **full space** (no symmetry): the full-sheet Hessian with the clamps imposed
has no negative (or zero) eigenvalue.  It is block diagonal in the mirror sectors of the symmetric state
(``mirror_sectors``: every field's x- and/or y-parity flipped), so each sector's Hessian is factorized —
a Cholesky factor exists iff it has no negative (or zero) eigenvalue — and otherwise its negative
eigenvalues are counted by Sylvester inertia of a SuperLU LDLᵀ (``fem.eigen.inertia``); the counts add
up to the full sheet's (Sylvester; tested against the assembled full-sheet Hessian).
``meta.converged`` is True only when the reduced Newton converged and that certificate holds.
When the lowest symmetric branch is a saddle (found on ci 0 of the ci default scene: both y-parities have
one negative eigenvalue, a near-free shift of the pattern across the width; and on ci 0 of the benchmark
scene, where the y-odd saddle lies below the certified y-even minimum), it is left along its unstable
direction by a minimization in the half space (ζ even in x, no parity in y, ``escape_class``), which is
certified the same way and listed as a further branch.

Starts (``Scene.start``):
  * ``"threshold"``: the threshold mode of the class (the largest ε-eigenvalue μ of −G v = μ A v about
    the planar state on this mesh, ``fem.eigen``; ε_c = μ₁ is reported) plus seeded noise (10 %);
  * ``"default"``: the threshold mode without noise (the documented path);
  * ``"sine<k>"``: ζ₀ ∝ cos²(πx/L̃) cos(2πk y) in the y-even class, cos²(πx/L̃) sin(2πk y) in the
    y-odd class (k full periods across the width in both);
  * ``"random"``: seeded smooth noise cos²(πx/L̃) Σ_m r_m cos(2πm y + φ_m), m ≤ 20.
  Every seed is scaled to max|ζ₀| = A₀ = λ₀ √(ν T̃)/(2π) (the amplitude–wavelength slaving scale of
  Sec. II.B with Φ² ~ ν T̃, λ₀ = 1/k or 0.2 W); then the in-plane field is relaxed for it and its
  amplitude optimized along the seed (``relaxed_start``: exact, U is a quadratic in c² there).
  The starts are built in ``starts``; the fields are sampled by ``field``.

Unknown scaling: the Newton systems are solved in p = q / s with s = 1/√diag(H_ref) (``SCALINGS``:
"jacobi"), H_ref the linear in-plane stiffness plus, for ζ, B·A + T̃·(tension-scale geometric
stiffness) (``FvKProblem.reference_diagonal``).  That keeps the scaled Hessian's diagonal O(1) for any
ε (the bending part B·A_ii ~ ε T̃ h⁻⁴ shrinks with ε, the tension part does not).  The convergence test
is the Newton decrement (scaling invariant), and the result does not depend on s (tested).  A 1-norm
condition estimate of the scaled Hessian at the solution is reported (``diagnostics``).

Modules
-------
``class_solve`` (one symmetry class minimized from a start: the unknown scaling, the Newton solve),
``certificate`` (the full-space certificate over the mirror sectors, the escape from a saddle, the
branches), ``starts`` (the planar state, the threshold mode, the seeds), ``field`` (the fields sampled,
the wrinkle count, prolongation), ``ladder`` and ``nested`` (the wavelength-sized ladder and the nested
solve on it), ``driver`` (:func:`solve_wrinkled`: the mesh, the classes, the Solution).
NOTE: a module constant that a study changes (``driver.TIME_BUDGET``, ``class_solve.IN_PLANE_RELAXATION``,
``certificate.ESCAPE``, ...) is read where it is defined: set it on that module, not on this package.
"""

from solvers.fem.wrinkled.certificate import (certify_full_space, mirror_sectors, saddle_to_escape,
                                              unstable_direction)
from solvers.fem.wrinkled.class_solve import SCALINGS, ClassSolve, energy_scale, solve_class
from solvers.fem.wrinkled.driver import (ROWS_NEEDED, WRINKLE_Y_SHARE, Y_PARITIES, solve, solve_wrinkled,
                                         wrinkle_nodes)

__all__ = [
    "Y_PARITIES",
    "SCALINGS",
    "WRINKLE_Y_SHARE",
    "ROWS_NEEDED",
    "wrinkle_nodes",
    "energy_scale",
    "ClassSolve",
    "solve_class",
    "certify_full_space",
    "mirror_sectors",
    "saddle_to_escape",
    "unstable_direction",
    "solve_wrinkled",
    "solve",
]
