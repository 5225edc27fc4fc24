"""Tension-field (ε = 0) state of the FEM solver: minimize the relaxed membrane energy.

Model (Xin & Davidovitch, Part II, Sec. II.B–C and Sec. IV; App. A).  A sheet with stretching modulus
Y and no bending rigidity: the enthalpy (Eq. 1–2) over in-plane displacements u = (u_x, u_y),

    U_TFT[u] = ∫ w_relaxed(sym ∇u) dx dy − Work,        Work = 2 T W u_x(L/2)   (load control),

with the Pipkin-relaxed plane-stress density of ``solvers.fem.relaxed`` (compression is wasted into
free wrinkles; σ_TFT is compression-free, Eq. 8).  For displacement control u_x(±L̃/2) = ±T̃L̃/2 and
U = E.  Clamps: u_y = 0 ("clamped") or free ("sliding", a verification scene); long edges free.

Where each piece lives: the mesh (P2 vector elements on a structured triangulation graded towards the
clamps and the free edges, symmetric under x → −x and y → −y) is ``tension_field_grid``: the one mesher
``mesh.ribbon_mesh`` with ``mesh.TENSION_FIELD_GRADING`` and the blocked triangle numbering; the
discrete problem (quadrature of order 4, regime per quadrature point) ``relaxed_problem``; clamps,
mirror conditions and the rigid grip (one reduced unknown a, u_x = ±a on the two clamps) ``ribbon``;
the point locator and samplers ``sampling``; the diagnostics ``diagnostics``; the solve ``driver``.

Solver (default, ``continuation`` in ``semismooth.py``): the exact relaxed density is C¹ but not C², and on
the ribbon the planar bulk is marginal (e₂ ≈ −ν e₁), so quadrature points near the free edges sit on
the taut/wrinkled boundary; semismooth Newton on it stalls at residuals ~1e-5 on meshes ≳ 3000
triangles.  Instead, Newton minimizes the smoothed enthalpy U_h (``relaxed.smoothed_energy``, the C^∞
softplus square of width h = η T̃ in place of (·)₊²) for η = 1e-1, 1e-2, …, 1e-6, each stage warm
started from the previous one; U_h is convex with a Lipschitz Hessian, so each stage converges
quadratically in a few iterations.  Convergence is then judged on the *exact* relaxed enthalpy (a few
semismooth steps on it follow if needed): ‖Pᵀ∇U‖₂ ≤ rtol · ‖R‖₂ with rtol = 1e-10, R being the nodal
reaction forces on the clamps of the Hookean (planar) solution on the same mesh (a force scale ≈ T̃ on
that mesh).  The returned displacement, energy, stress (``sample_stress``: the exact relaxed stress)
and scalars are those of the exact density at the final iterate.  The Newton matrix is regularized by
δ·D_Hooke at the wrinkled/slack quadrature points, δ = 1e-12 for the continuation (NOTE: δ = 1e-6
stalls it: the soft mode of the wrinkled zone has curvature ~1e-6·Hooke) and δ = 1e-6 for
``method="newton"`` (plain semismooth Newton on the exact density, the earlier method, kept for
comparison).

Symmetry: the mesh, the clamps and the load are invariant under x → −x and y → −y, and the relaxed
problem is convex, so the mirror-symmetrized average of any minimizer is a minimizer (the stress field
is the same, the displacement one of the equally good ones).  By default (``quarter=True``) the solve is
on the quadrant [0, L̃/2] × [0, ½] of the same mesh with u_x = 0 on x = 0 and u_y = 0 on y = 0, a quarter
of the work, and the fields are mirrored back (u_x odd in x, u_y odd in y); ``quarter=False`` solves the
full sheet (the two agree to rounding: ``test_quarter_equals_full_sheet``), at ≈ 4× the cost.

Cost bound: every solve stops after ``default_time_budget(n_triangles)`` CPU seconds of the solving
thread (``solvers.api.budget_clock``; 10 ms per solved triangle, clipped to [10, 120] s) and then returns
converged = False with the reason in ``meta.message``; measured runs on the shared 2-core machine are in
benchmarks/RESULTS_tension_field_fem.md (ci 0: ≈ 4 s on the quadrant, converged).
NOTE: the bound was on wall seconds until 2026-12-20; at load ≈ 20 the ci 0 solves then ran out of it
(NOT CONVERGED after 11–26 iterations, where they converge in 4–8 s alone) and 8 ci verdicts changed.
CPU time advances only while the thread runs, so the load no longer changes the rows.

The initial guess is the planar (Hookean) solution, computed on the same mesh (it also gives the
planar reference values U_plane, x*_plane reported in ``diagnostics``), or, with mesh sequencing, the
solution on the next coarser mesh; ``scene.seed ≠ 0`` adds a seeded random smooth transverse
contraction to it, to probe non-uniqueness of the displacement.  Scalars and profiles
(``Solution.diagnostics``, ``profiles``): see ``diagnostics``.
"""

from solvers.fem.tension_field.driver import (default_time_budget, solve, solve_tension_field,
                                             tension_field_grid)

__all__ = ["default_time_budget", "tension_field_grid", "solve", "solve_tension_field"]
