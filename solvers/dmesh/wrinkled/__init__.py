r"""Wrinkled state (0 < ε ≪ ε_c) of the clamped, stretched ribbon on the 3D dmesh with bending.

Model (Xin & Davidovitch, Part II, Sec. II Eq. 1–3, Sec. III and Sec. V; the paper's Surface Evolver model)
------------------------------------------------------------------------------------------------------
Minimize the enthalpy (:mod:`solvers.dmesh.sheet_energy`, Eq. U1)

    U[u] = E_s[u] + E_b[u] − 2 T W a,      B = ε T W²  (units Y W², W = 1),

E_s the Green–Lagrange stretching energy (SE's ``linear_elastic``, Eq. S1 of
:mod:`solvers.dmesh.stretching`), E_b the discrete Kirchhoff bending energy with its Gaussian term
(Eq. B1–B2 of :mod:`solvers.dmesh.bending`; NOTE: the paper used SE's star curvatures, see that module),
over the vertex displacements (u_x, u_y, ζ).  Clamps x = ±L̃/2: u_y = 0, ζ = 0 (dofs removed) and
∂ₓζ = 0 (mirror ghosts of the bending stencil); the grips are rigid (u_x = ±a, load control) or
prescribed (displacement control); the long edges are free (natural conditions of Eq. B1).

Symmetry and parity
-------------------
The solve is on the mirror-symmetric subspace S1(p_x, p_y) (:mod:`solvers.dmesh.symmetry`): u_x odd in x,
u_y odd in y, ζ with parity (p_x, p_y); exact by the principle of symmetric criticality.  p_x = +1 (the
threshold mode and the paper's patterns are even in x); the y-parity is not known in advance, so both
p_y = +1 (a crest on the midline, the paper's Fig. 6) and p_y = −1 are solved and the lower certified
energy is returned; every parity's minimum is a ``Branch``.

Start (``Scene.start``; the seed of all noise is ``scene.seed``)
-----------------------------------------------------------------
The planar state on the same mesh (:mod:`solvers.dmesh.planar`) plus ζ₀:

* ``"default"``: the most unstable mode of the planar state *at this ε* in the parity class (lowest
  eigenvector of the planar Hessian, LOBPCG), i.e. the threshold instability continued down to this ε;
* ``"threshold"``: the buckling mode at ε_c (Eq. K2 of :mod:`solvers.dmesh.buckling`; the first of
  ``scene.n_modes`` modes with weight in the parity class);
* ``"sine<k>"``: b(x) cos(2πk y) (y-even class) or b(x) sin(2πk y) (y-odd class), b(x) = cos²(πx/L̃)
  (ζ = ∂ₓζ = 0 at the clamps);
* ``"random"``: seeded noise only, ζ₀ = 10⁻³ h ξ, ξ uniform in [−1, 1].

A mode or sine seed is scaled along its own ray to the minimum of U (doubling from 10⁻³ h), then
noise of 10⁻³ of that amplitude is added.  The minimizer is the negative-curvature Newton method of
:mod:`solvers.dmesh.nc_newton` with the exact Hessian K = K_s + K_b (``hessian="exact"``;
μ-regularized where indefinite) and negative-curvature steps, so a saddle is never accepted by the gradient
alone.

Certificate
-----------
``converged`` only if, at the expanded full-sheet state, ‖∇U‖₂ ≤ rtol · 2T̃W over **all** unknowns and the
full constrained Hessian has no negative eigenvalue, counted by inertia in each of the four mirror sectors
(exact block diagonalization at a symmetric state): a sparse Cholesky (CHOLMOD if installed, else
SuperLU without pivoting) succeeds ⇔ the block is positive definite; where it fails the negative pivots of
an LDLᵀ are counted (:func:`solvers.dmesh.eigen.inertia`).

Resolution
----------
``h_across`` is the row spacing across the width (rows are straight, uniform in y); ``rows_needed`` =
:data:`ROWS_NEEDED`, the rows per wavelength for 1 % on λ, A and U (measured, see its comment).
Modules
-------
``problem`` (one parity class: the quarter or half subspace and U on it), ``starts`` (the seed
directions), ``parity`` (one parity's minimization, the half-sheet continuation of a saddle),
``certificate`` (gradient and inertia over the full space), ``driver`` (:func:`solve_wrinkled`: mesh
continuation, the parities, the Solution).
"""

from solvers.dmesh.wrinkled.certificate import certify, certify_half, count_negative
from solvers.dmesh.wrinkled.driver import CONTINUATION_H, ROWS_NEEDED, coarser_level, solve, solve_wrinkled
from solvers.dmesh.wrinkled.problem import (
    HalfProblem,
    WrinkledProblem,
    build_half_problem,
    build_wrinkled_problem,
)

__all__ = ["ROWS_NEEDED", "CONTINUATION_H", "WrinkledProblem", "HalfProblem", "build_wrinkled_problem",
           "build_half_problem", "certify", "certify_half", "count_negative", "coarser_level", "solve",
           "solve_wrinkled"]
