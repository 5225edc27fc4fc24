r"""Tension-field (ε = 0) state of the clamped, stretched ribbon on a 3D triangulated sheet.

Model (Xin & Davidovitch, Part II, Sec. II.B–C, Sec. IV and App. A): a Hookean sheet with finite
stretching modulus and **zero bending modulus**, simulated as the paper did with Surface Evolver — the
discrete Green–Lagrange stretching energy E_s (:mod:`solvers.dmesh.stretching`, Eq. S1) of the full 3D
vertex displacements (u_x, u_y, ζ), no bending energy, started from a randomly perturbed planar state.
Any compression is relaxed by out-of-plane folds whose only length scale is the mesh ("as the mesh is made
denser, the shape appears to be rougher", Sec. IV); the macroscale fields are expected to converge.

Boundary conditions on the full sheet [−L̃/2, L̃/2] × [−½, ½] (W = 1, stresses in units of Y):
ζ = 0 and (``clamp="clamped"``) u_y = 0 on x = ±L̃/2; ``loading="displacement"``: u_x = ±T̃L̃/2 there;
``loading="load"``: u_x = ±a (one rigid-grip unknown a), enthalpy U = E_s − 2 T W a (Eq. 1–2).

Symmetry reduction (default, ``symmetry="quarter"``)
----------------------------------------------------
The reference mesh is the mirror image of the planar solver's quarter mesh
(:func:`~solvers.dmesh.mesh.mirror_quarter`), so the mesh, the clamps and the load are exactly invariant under
x → −x and y → −y, and so is the discrete energy E_s (it depends on the displacement only through the
Green–Lagrange strain of each flat facet, which a reflection of the facet together with its displacement maps
onto itself, ζ → ±ζ included).  The mirrors act on displacement fields as

    (u_x, u_y, ζ)(x, y) → (−u_x, u_y, p_x ζ)(−x, y),   (u_x, u_y, ζ)(x, y) → (u_x, −u_y, p_y ζ)(x, −y),   (S1)

and the fields fixed by both form the symmetric subspace S1(p_x, p_y).  A critical point of U restricted
to S1 is a critical point of the full U (principle of symmetric criticality, Palais, Commun. Math. Phys.
69, 1979: the gradient of an invariant function at a fixed point is itself fixed, hence lies in S1), so
minimizing on the quarter [0, L̃/2] × [0, ½]
(:func:`~solvers.dmesh.sheet_problem.build_quarter_problem`: u_x = 0 on x = 0, u_y = 0 on y = 0, ζ = 0
on a mirror line where its parity is odd; energy 4 E_s(quarter), which equals the full E_s identically on S1)
and mirroring back (:func:`~solvers.dmesh.symmetry.expand_quarter`) is exact, not an approximation.  Measured
(benchmarks/RESULTS_tension_field_dmesh.md): the full-sheet solves from random ζ₀ converge to p_x = p_y = +1
(the row-alternating zigzag; y = 0 is a vertex row), to ~10⁻⁸ relative.  What symmetry cannot give is
stability: the symmetric minimizer may be a saddle of the full energy.  So the expanded state is checked
once in the full space — ‖∇U‖₂ over all unknowns and λ_min(K, M) over all four symmetry sectors
(:func:`~solvers.dmesh.symmetry.sector_bases`; at a symmetric state K is block-diagonal in them, so this is
the full λ_min at quarter-size cost) — and if λ_min < −κ the minimization continues on the full sheet from
that state
(``meta.extra["full_continuation"]``).  ``symmetry="none"`` solves on the full sheet throughout.

Start (still a perturbed planar state, as the paper's): ``start="random"``: the planar solution on the
same mesh plus ζ₀ = a₀ h ξ, ξ uniform in [−1, 1] per vertex (``scene.seed``).  ``start="continuation"``
(default): the same, but first the next coarser level is solved (recursively, down to the coarsest level
with h ≤ FOLD_H, which starts "random") and its in-plane field and fold envelope are prolonged onto
this mesh (:func:`~solvers.dmesh.tension_field.continuation.prolong`) before ζ₀ is added; the step count then
no longer pays for the slow spreading of the folds from the seeded noise (209 → 32 steps at ci 0, 492 → 40 at
ci +1).

Reported fields
---------------
* ``sample_stress``: the second Piola–Kirchhoff stress S (Eq. S2) per triangle, area-averaged to vertices
  and interpolated linearly (as :mod:`solvers.dmesh.planar`).  NOTE: with mesh-scale folds S is the stress
  of each flat facet, referred to the reference configuration — the macroscale TFT stress is its average.
* ``sample_displacement``: vertex (u_x, u_y, ζ), interpolated; (u_x, u_y) is the displacement of the
  planar projection (Δ̃, Eq. 10, uses u_y at the free edges); ζ is mesh-scale rough.
* ``confinement(x)`` (and ``diagnostics["phi2_direct_center"]`` at x = 0): Φ²(0), the excess transverse
  arclength wasted by the folds (Eq. 9 and the remark after Eq. 13), measured directly from the deformed
  facets as
      Φ²(x) = (1/W) ∫ [ |∂_y 𝐱| − |∂_y 𝐱_∥| ] dy,     𝐱 = 𝐗 + 𝐮,  𝐱_∥ = its planar projection,   (P1)
  i.e. the length of a transverse material line minus the length of its planar projection — exact for the
  piecewise-flat surface, and equal to (1/2W)∫(∂_yζ)² dy up to O(T̃, (∂_yζ)²) relative corrections.  (P1)
  is chosen over Eq. 9's integrand because the slaving identity Φ² = Δ̃ − νT̃ (Eq. 11) is exactly a
  length balance (deformed length ≈ 1 − νT̃, projected length = 1 − Δ̃); ½(∂_yζ)² is reported too
  (``phi2_eq9_center``).  x-averages over a slab |x| ≤ b/2, b = 0.1 W (well above the mesh size).
* ``profiles["phi2_direct"]``: (x, Φ²(x)) from (P1) in slabs of width b.

Modules
-------
``continuation`` (the perturbed planar start, mesh continuation), ``confinement`` (Φ² and Δ̃ measured
from the facets), ``driver`` (:func:`solve_tension_field`, the full-space check, the Solution).  The
pieces the wrinkled state shares stand beside the states: :mod:`solvers.dmesh.sheet_problem` (the
constrained enthalpy on the full sheet or the symmetric quarter), :mod:`solvers.dmesh.stretching_hessian`
(the PSD tension-field Hessian K⁺, Eq. H2), :mod:`solvers.dmesh.nc_newton` (the negative-curvature
Newton method) and :mod:`solvers.dmesh.spd_factor` (its sparse Cholesky factor).
"""

from solvers.dmesh.symmetry import sector_bases
from solvers.dmesh.tension_field.confinement import SLAB, confinement_density
from solvers.dmesh.tension_field.continuation import FOLD_H, coarser_foldable
from solvers.dmesh.tension_field.driver import full_space_check, solve, solve_tension_field

__all__ = [
    "FOLD_H",
    "SLAB",
    "coarser_foldable",
    "confinement_density",
    "full_space_check",
    "sector_bases",
    "solve",
    "solve_tension_field",
]
