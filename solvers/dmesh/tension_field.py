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
The reference mesh is the mirror image of the planar solver's quarter mesh (:func:`mirror_quarter`), so the
mesh, the clamps and the load are exactly invariant under x → −x and y → −y, and so is the discrete energy
E_s (it depends on the displacement only through the Green–Lagrange strain of each flat facet, which a
reflection of the facet together with its displacement maps onto itself, ζ → ±ζ included).  The mirrors
act on displacement fields as

    (u_x, u_y, ζ)(x, y) → (−u_x, u_y, p_x ζ)(−x, y),     (u_x, u_y, ζ)(x, y) → (u_x, −u_y, p_y ζ)(x, −y),  (S1)

and the fields fixed by both form the symmetric subspace S1(p_x, p_y).  A critical point of U restricted
to S1 is a critical point of the full U (principle of symmetric criticality, Palais, Commun. Math. Phys.
69, 1979: the gradient of an invariant function at a fixed point is itself fixed, hence lies in S1), so
minimizing on the quarter [0, L̃/2] × [0, ½] (:func:`build_quarter_problem`: u_x = 0 on x = 0, u_y = 0 on
y = 0, ζ = 0 on a mirror line where its parity is odd; energy 4 E_s(quarter), which equals the full E_s
identically on S1) and mirroring back (:func:`expand_quarter`) is exact, not an approximation.  Measured
(benchmarks/RESULTS_tension_field_dmesh.md): the full-sheet solves from random ζ₀ converge to p_x = p_y = +1
(the row-alternating zigzag; y = 0 is a vertex row), to ~10⁻⁸ relative.  What symmetry cannot give is
stability: the symmetric minimizer may be a saddle of the full energy.  So the expanded state is checked
once in the full space — ‖∇U‖₂ over all unknowns and λ_min(K, M) over all four symmetry sectors
(:func:`sector_bases`; at a symmetric state K is block-diagonal in them, so this is the full λ_min at
quarter-size cost) — and if λ_min < −κ the minimization continues on the full sheet from that state
(``meta.extra["full_continuation"]``).  ``symmetry="none"`` solves on the full sheet throughout.

Start (still a perturbed planar state, as the paper's): ``start="random"``: the planar solution on the
same mesh plus ζ₀ = a₀ h ξ, ξ uniform in [−1, 1] per vertex (``scene.seed``).  ``start="continuation"``
(default): the same, but first the next coarser level is solved (recursively, down to the coarsest level
with h ≤ FOLD_H, which starts "random") and its in-plane field and fold envelope are prolonged onto
this mesh (:func:`_prolong`) before ζ₀ is added; the step count then no longer pays for the slow spreading
of the folds from the seeded noise (209 → 32 steps at ci 0, 492 → 40 at ci +1).

Reported fields
---------------
* ``sample_stress``: the second Piola–Kirchhoff stress S (Eq. S2) per triangle, area-averaged to vertices
  and interpolated linearly (as :mod:`solvers.dmesh.planar`).  NOTE: with mesh-scale folds S is the stress
  of each flat facet, referred to the reference configuration — the macroscale TFT stress is its average.
* ``sample_displacement``: vertex (u_x, u_y, ζ), interpolated; (u_x, u_y) is the displacement of the
  planar projection (Δ̃, Eq. 10, uses u_y at the free edges); ζ is mesh-scale rough.
* ``confinement(x)`` (and ``diagnostics["phi2_direct_center"]`` at x = 0): Φ²(0), the excess transverse arclength wasted by the folds (Eq. 9 and
  the remark after Eq. 13), measured directly from the deformed facets as
      Φ²(x) = (1/W) ∫ [ |∂_y 𝐱| − |∂_y 𝐱_∥| ] dy,     𝐱 = 𝐗 + 𝐮,  𝐱_∥ = its planar projection,   (P1)
  i.e. the length of a transverse material line minus the length of its planar projection — exact for the
  piecewise-flat surface, and equal to (1/2W)∫(∂_yζ)² dy up to O(T̃, (∂_yζ)²) relative corrections.  (P1)
  is chosen over Eq. 9's integrand because the slaving identity Φ² = Δ̃ − νT̃ (Eq. 11) is exactly a
  length balance (deformed length ≈ 1 − νT̃, projected length = 1 − Δ̃); ½(∂_yζ)² is reported too
  (``phi2_eq9_center``).  x-averages over a slab |x| ≤ b/2, b = 0.1 W (well above the mesh size).
* ``profiles["phi2_direct"]``: (x, Φ²(x)) from (P1) in slabs of width b.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from solvers.api import Resolution, Scene, Solution, SolveMeta
from solvers.dmesh.constraints import TOL, clamp_constraints, prolongation
from solvers.dmesh.mesh import TriangleLocator, mirror_quarter, mirror_quarter_sources, vertex_average
from solvers.dmesh.planar import planar_mesh, solve_planar
from solvers.dmesh.stretching import (
    ReferenceTriangles,
    displacement_gradient,
    reference_triangles,
    second_piola_kirchhoff,
    stretching_energy,
    stretching_gradient,
)
from solvers.dmesh.symmetry import expand_quarter, sector_bases
from solvers.dmesh.tft_hessian import ReducedAssembler, element_hessians
from solvers.dmesh.tft_minimize import NCNewtonResult, nc_newton_minimize, second_order_check

__all__ = [
    "TensionFieldProblem",
    "build_quarter_problem",
    "build_tension_field_problem",
    "confinement_density",
    "expand_quarter",
    "full_space_check",
    "sector_bases",
    "solve",
    "solve_tension_field",
]

Y_MODULUS = 1.0
#: Slab width (units of W) of the x-averages of Φ²(x) and Δ̃(x).
SLAB = 0.1
#: Coarsest nominal mesh size (units of W) used as a continuation start.  Measured (T̃ = 0.01, L̃ = 8):
#: ci −1 (h = 0.083) folds, ci −2 (h = 0.165) does not — there the planar state is a stable discrete
#: minimum (benchmarks/RESULTS_tension_field_dmesh.md).
FOLD_H = 0.1


@dataclass(frozen=True)
class TensionFieldProblem:
    """3D problem on the full sheet: unknowns q = (free dofs of (u_x, u_y, ζ), [grip a]); u = u_bc + P q.

    Attributes
    ----------
    ref : ReferenceTriangles
    P : csr_matrix, shape (3n, n_q)
        Prolongation (dof = 3·vertex + component); the grip column has ±1 on the clamp u_x dofs.
    u_bc : ndarray, shape (3n,)
        Prescribed displacements (clamp u_x for displacement control).
    work_rate : float
        ∂Work/∂a = 2 T W for load control, 0 otherwise.
    mass : ndarray, shape (n_q,)
        Lumped reference area of each unknown (sum over the clamp for the grip).
    right_clamp, left_clamp : ndarray of int
    assembler : ReducedAssembler
        Scatters element Hessians straight into Pᵀ K P.
    multiplicity : float
        Copies of ``ref`` that make up the sheet: 1 (full mesh) or 4 (quarter, :func:`build_quarter_problem`).
    dof_scale : ndarray or None
        q = dof_scale · u on the free dofs (None: 1), the √n_v scaling of :func:`build_quarter_problem`.
    """

    ref: ReferenceTriangles
    L: float
    nu: float
    T: float
    loading: str
    clamp: str
    P: sp.csr_matrix
    PT: sp.csr_matrix
    u_bc: np.ndarray
    free: np.ndarray
    work_rate: float
    mass: np.ndarray
    right_clamp: np.ndarray
    left_clamp: np.ndarray
    assembler: ReducedAssembler
    multiplicity: float = 1.0
    dof_scale: np.ndarray | None = None

    @property
    def n_unknowns(self) -> int:
        return int(self.P.shape[1])

    def displacement(self, q: np.ndarray) -> np.ndarray:
        """Vertex displacements (n, 3) = (u_x, u_y, ζ)."""
        return (self.u_bc + self.P @ q).reshape(-1, 3)

    def unknowns(self, u: np.ndarray) -> np.ndarray:
        """q from a displacement (n, 3) satisfying the constraints (inverse of :meth:`displacement`)."""
        flat = np.asarray(u, float).ravel()
        q = flat[self.free] if self.dof_scale is None else flat[self.free] * self.dof_scale
        if self.loading == "load":
            q = np.append(q, flat[3 * self.right_clamp[0]])
        return q

    def grip(self, q: np.ndarray) -> float:
        return float(q[-1]) if self.loading == "load" else 0.5 * self.T * self.L

    def enthalpy(self, q: np.ndarray) -> float:
        """U = E_s − 2TW a (load) or E_s (displacement), units of Y W²."""
        e = self.multiplicity * stretching_energy(self.ref, self.displacement(q), Y_MODULUS, self.nu)
        return e - self.work_rate * q[-1] if self.loading == "load" else e

    def gradient(self, q: np.ndarray) -> np.ndarray:
        g = self.PT @ stretching_gradient(self.ref, self.displacement(q), Y_MODULUS, self.nu).ravel()
        if self.multiplicity != 1.0:
            g *= self.multiplicity
        if self.loading == "load":
            g[-1] -= self.work_rate
        return g

    def hessians(self, q: np.ndarray) -> tuple[sp.csr_matrix, sp.csr_matrix]:
        """(K, K⁺) restricted to the unknowns (Eq. H1, H2 of :mod:`solvers.dmesh.tft_hessian`)."""
        Ke, Kpe = element_hessians(self.ref, self.displacement(q), Y_MODULUS, self.nu)
        if self.multiplicity != 1.0:
            Ke *= self.multiplicity
            Kpe *= self.multiplicity
        return self.assembler.assemble(Ke), self.assembler.assemble(Kpe)

    def reaction_tension(self, q: np.ndarray) -> float:
        """Clamp reaction per unit reference width, averaged over both clamps (nominal stress)."""
        g = stretching_gradient(self.ref, self.displacement(q), Y_MODULUS, self.nu)
        return float(0.5 * (g[self.right_clamp, 0].sum() - g[self.left_clamp, 0].sum()))


def build_tension_field_problem(points: np.ndarray, triangles: np.ndarray, scene: Scene) -> TensionFieldProblem:
    """Constraints on the full-sheet mesh (see module docstring).  ``clamp="sliding"``: u_y is free on the
    clamps except at their midpoint vertex (y = 0), which removes the rigid translation in y."""
    ref = reference_triangles(points, triangles)
    n = ref.n_vertices
    X = ref.points
    L, T = scene.L, scene.T
    c = clamp_constraints(X, scene, 3, quarter=False)
    right, left, u_bc = c.right, c.left, c.u_bc
    P, free = prolongation(c, scene.loading == "load")
    vmass = np.bincount(ref.triangles.ravel(), weights=np.repeat(ref.area / 3.0, 3), minlength=n)
    mass = P.multiply(P).T @ np.repeat(vmass, 3)  # diagonal of Pᵀ M P (M lumped; one nonzero per row of P)
    return TensionFieldProblem(
        ref=ref, L=L, nu=scene.nu, T=T, loading=scene.loading, clamp=scene.clamp, P=P, PT=P.T.tocsr(),
        u_bc=u_bc, free=free, work_rate=2.0 * T if scene.loading == "load" else 0.0, mass=np.asarray(mass),
        right_clamp=right, left_clamp=left, assembler=ReducedAssembler(ref.triangles, P),
    )


def build_quarter_problem(
    points: np.ndarray, triangles: np.ndarray, scene: Scene, zeta_parity: tuple[int, int] = (1, 1)
) -> TensionFieldProblem:
    """The full-sheet problem restricted to the mirror-symmetric subspace, on the quarter mesh.

    ``points, triangles``: the quarter mesh of [0, L̃/2] × [0, ½] whose :func:`mirror_quarter` image is the
    full mesh.  The symmetric subspace (S1 of the module docstring) is u_x odd in x and even in y, u_y even
    in x and odd in y, ζ with parity ``zeta_parity = (p_x, p_y)`` (+1 even, −1 odd).  On the mirror lines
    that fixes u_x = 0 (x = 0), u_y = 0 (y = 0) and ζ = 0 where its parity is odd.

    NOTE: the unknowns are scaled, q_k = √n_v · u_k (n_v = 4, 2, 1 images of vertex v in the full mesh),
    so that on the subspace the Euclidean norm of ∇_q U equals the full-sheet ‖∇U‖₂ and the lumped mass
    equals the full vertex area: the gradient criterion and κ mean exactly what they mean for the full
    solve.  U = 4 E_s(quarter) − 2TW a is the full-sheet enthalpy (``multiplicity`` = 4).
    """
    ref = reference_triangles(points, triangles)
    n = ref.n_vertices
    X = ref.points
    L, T = scene.L, scene.T
    if X[:, 0].min() < -TOL or X[:, 1].min() < -TOL:
        raise ValueError("build_quarter_problem needs the quarter mesh x ≥ 0, y ≥ 0")
    c = clamp_constraints(X, scene, 3, quarter=True)
    right, u_bc = c.right, c.u_bc
    on_x = np.abs(X[:, 0]) < TOL
    on_y = np.abs(X[:, 1]) < TOL
    if zeta_parity[0] < 0:
        c.fixed[3 * np.flatnonzero(on_x) + 2] = True
    if zeta_parity[1] < 0:
        c.fixed[3 * np.flatnonzero(on_y) + 2] = True
    n_images = (np.where(on_x, 1, 2) * np.where(on_y, 1, 2)).astype(float)
    # one grip unknown, no images: its entries stay 1 (grip_vals)
    P, free = prolongation(c, scene.loading == "load", 1.0 / np.sqrt(np.repeat(n_images, 3)))
    scale = np.sqrt(n_images[free // 3])
    multiplicity = 4.0
    vmass = np.bincount(ref.triangles.ravel(), weights=np.repeat(ref.area / 3.0, 3), minlength=n)
    mass = multiplicity * (P.multiply(P).T @ np.repeat(vmass, 3))
    return TensionFieldProblem(
        ref=ref, L=L, nu=scene.nu, T=T, loading=scene.loading, clamp=scene.clamp, P=P, PT=P.T.tocsr(),
        u_bc=u_bc, free=free, work_rate=2.0 * T if scene.loading == "load" else 0.0, mass=np.asarray(mass),
        right_clamp=right, left_clamp=np.zeros(0, np.int64), assembler=ReducedAssembler(ref.triangles, P),
        multiplicity=multiplicity, dof_scale=scale,
    )


def confinement_density(ref: ReferenceTriangles, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per-triangle wasted transverse length per unit reference length, Eq. (P1) and Eq. 9's integrand.

    Returns
    -------
    w_arc : ndarray, shape (m,)
        |∂_y 𝐱| − |∂_y 𝐱_∥| with ∂_y 𝐱 = (∂_y u_x, 1 + ∂_y u_y, ∂_y ζ) the deformed image of ŷ.
    w_eq9 : ndarray, shape (m,)
        ½ (∂_y ζ)².
    """
    H = displacement_gradient(ref, u)  # (m, 3, 2)
    a = H[:, :, 1].copy()
    a[:, 1] += 1.0
    par = np.hypot(a[:, 0], a[:, 1])
    return np.sqrt(par * par + a[:, 2] ** 2) - par, 0.5 * a[:, 2] ** 2


def _slab_profile(ref: ReferenceTriangles, w: np.ndarray, L: float, slab: float) -> tuple[np.ndarray, np.ndarray]:
    """(x_c, (1/W)∫ w dy) averaged over slabs of width ``slab`` (area-weighted triangle centroids)."""
    xc = ref.points[ref.triangles, 0].mean(axis=1)
    nb = max(1, int(round(L / slab)))
    edges = np.linspace(-0.5 * L, 0.5 * L, nb + 1)
    k = np.clip(np.searchsorted(edges, xc, side="right") - 1, 0, nb - 1)
    num = np.bincount(k, weights=ref.area * w, minlength=nb)
    return 0.5 * (edges[1:] + edges[:-1]), num / np.diff(edges)  # W = 1


def _center_average(ref: ReferenceTriangles, w: np.ndarray, slab: float, x0: float = 0.0) -> float:
    """Area average of ``w`` over the triangles whose centroid lies within ``slab``/2 of x = x0."""
    xc = ref.points[ref.triangles, 0].mean(axis=1)
    sel = np.abs(xc - x0) <= 0.5 * slab
    return float(np.sum(ref.area[sel] * w[sel]) / (np.sum(ref.area[sel])))


def _slab_average_at(ref: ReferenceTriangles, w: np.ndarray, slab: float, x: np.ndarray) -> np.ndarray:
    """Φ²(x) of Eq. (P1): ``_center_average`` around each x (the Solution's ``confinement``)."""
    return np.array([_center_average(ref, w, slab, float(x0)) for x0 in np.atleast_1d(x)])


def _start(problem: TensionFieldProblem, scene: Scene, resolution: Resolution, mesh, amplitude: float,
           symmetric: bool) -> tuple[np.ndarray, float, Solution]:
    """Planar solution on the same mesh (quarter or full), plus the seeded out-of-plane perturbation."""
    planar = solve_planar(scene.replace(state="planar", eps=0.0), resolution, symmetric=symmetric, mesh=mesh)
    X = problem.ref.points
    u = planar.sample_displacement(X[:, 0], X[:, 1]).T.copy()
    h = resolution.h(scene.L)
    rng = np.random.default_rng(scene.seed)
    xi = rng.uniform(-1.0, 1.0, size=X.shape[0])
    u[:, 2] = amplitude * h * xi
    u[problem.right_clamp, 2] = 0.0
    u[problem.left_clamp, 2] = 0.0
    # unknowns() drops whatever the constraints fix (clamps, odd-parity mirror lines)
    return problem.unknowns(u), float(planar.energy), planar


def _row_spacing(X: np.ndarray) -> float:
    ys = np.unique(np.round(X[:, 1], 12))
    return float(np.mean(np.diff(ys)))


def _prolong(problem: TensionFieldProblem, q: np.ndarray, coarse: Solution) -> np.ndarray:
    """Start on this mesh from a converged coarser state (mesh continuation), keeping the seeded ζ₀ in q.

    In-plane: the coarse (u_x, u_y), interpolated.  Out of plane: the coarse fold envelope |ζ_c|
    (interpolated vertex values) as this mesh's row-alternating zigzag, ζ = (dy/dy_c) |ζ_c| (−1)^j on
    vertex row j (y = j dy), which keeps Φ² ≈ 2ζ²/dy² — the folds of the converged solves (row-alternating
    under a smooth envelope, see benchmarks/RESULTS_tension_field_dmesh.md).
    NOTE: only the start depends on that observation: the minimizer and the full-space check decide
    the state.
    """
    X = problem.ref.points
    u = problem.displacement(q)
    Xc = coarse.points
    uc = coarse.sample_displacement(X[:, 0], X[:, 1]).T
    zc = np.abs(coarse.sample_displacement(Xc[:, 0], Xc[:, 1])[2])
    env = TriangleLocator.build(Xc, coarse.triangles).interpolate(zc, X[:, 0], X[:, 1])[0]
    dy, dyc = _row_spacing(X), _row_spacing(Xc)
    j = np.round(X[:, 1] / dy).astype(np.int64)
    u[:, :2] = uc[:, :2]
    u[:, 2] += env * (dy / dyc) * np.where(j % 2 == 0, 1.0, -1.0)
    u[problem.right_clamp, 2] = 0.0
    u[problem.left_clamp, 2] = 0.0
    return problem.unknowns(u)


def coarser_foldable(resolution: Resolution, L: float) -> Resolution | None:
    """The next coarser level of the same tier if its mesh can fold (h ≤ :data:`FOLD_H`), else None."""
    if resolution.level <= -6:
        return None
    c = Resolution(resolution.tier, resolution.level - 1)
    return c if c.h(L) <= FOLD_H else None


def full_space_check(problem: TensionFieldProblem, q: np.ndarray, nc_tol: float, seed: int,
                     sectors: dict[str, sp.csr_matrix] | None = None) -> dict:
    """Second-order check of a full-sheet state: ‖∇U‖₂/(2T̃W) and λ_min(K, M) over **all** unknowns.

    A critical point of the symmetric subspace is a critical point of the full energy (the subspace is
    the fixed-point set of the mirror group: principle of symmetric criticality, Palais 1979), but it can
    be unstable to a non-symmetric perturbation; this check says whether it is.  With ``sectors``
    (:func:`sector_bases`, valid at a mirror-symmetric state) λ_min is the minimum over the four sector
    pencils (R_sᵀ K R_s, R_sᵀ M R_s); without, one LOBPCG on the full pencil.
    """
    t = time.perf_counter()
    g = problem.gradient(q)
    K, Kp = problem.hessians(q)
    rng = np.random.default_rng(seed + 7919)
    per = {}
    if sectors is None:
        lam, _, info = second_order_check(K, Kp, problem.mass, rng)
        per["full"] = (lam, info["residual"])
    else:
        for name, R in sectors.items():
            RT = R.T.tocsr()
            Ms = np.asarray(R.multiply(R).T @ problem.mass).ravel()  # Rᵀ M R is diagonal: disjoint columns
            lam_s, _, info = second_order_check((RT @ K @ R).tocsr(), (RT @ Kp @ R).tocsr(), Ms, rng)
            per[name] = (lam_s, info["residual"])
    lam = min(v[0] for v in per.values())
    return {"residual": float(np.linalg.norm(g)) / (2.0 * problem.T), "lambda_min": lam,
            "stable": bool(lam >= -nc_tol), "per_sector": {k: v[0] for k, v in per.items()},
            "eig_residual": max(v[1] for v in per.values()), "wall": time.perf_counter() - t}


def solve_tension_field(
    scene: Scene,
    resolution: Resolution,
    *,
    symmetry: str = "quarter",
    zeta_parity: tuple[int, int] = (1, 1),
    start: str = "continuation",
    sector_check: bool = True,
    amplitude: float = 1e-3,
    rtol: float = 1e-8,
    nc_rtol: float = 1e-6,
    max_iter: int = 1000,
    time_limit: float = 300.0,
    mesh: tuple[np.ndarray, np.ndarray] | None = None,
) -> Solution:
    """Zero-bending state; options beyond :func:`solve` for tests and benchmarks.

    Parameters
    ----------
    symmetry : {"quarter", "none"}
        "quarter": minimize on the mirror-symmetric subspace S1 (quarter mesh, see the module docstring),
        then check the expanded state in the full space (gradient and λ_min) and, if it is unstable
        there, continue the minimization on the full sheet from it.  "none": full sheet throughout.
    zeta_parity : (int, int)
        Parity (+1 even, −1 odd) of ζ under x → −x and y → −y in the "quarter" mode.  (+1, +1) is what the
        full-sheet solves converge to on these meshes (row-alternating zigzag, y = 0 a vertex row).
    sector_check : bool
        Quarter mode: do the full-space λ_min check as four quarter-size sector eigenproblems
        (:func:`sector_bases`, exact at the symmetric state) instead of one full-size LOBPCG.
    start : {"continuation", "random"}
        "random": the planar state plus ζ₀ = a₀ h ξ.  "continuation": first solve the next coarser level
        of the tier (recursively, down to the coarsest one with h ≤ FOLD_H, which starts "random") and
        start from it prolonged (:func:`_prolong`) plus the same seeded ζ₀; falls back to "random" if
        no coarser level folds or the coarse solve did not converge or fold.
    amplitude : float
        a₀: perturbation ζ₀ = a₀ h ξ (h the nominal mesh size); 0 starts exactly at the planar saddle.
    rtol : float
        Gradient criterion ‖∇U‖₂ ≤ rtol · 2 T̃ W (the total clamp force), full-sheet norm.
    nc_rtol : float
        κ = nc_rtol · T̃ / h²: the negative curvature (mass-weighted, units Y/W²) below which the state
        counts as a local minimum.  At the planar saddle λ_min ≈ σ_yy,min (π/h)² ≈ −5·10⁻³ T̃ (π/h)².
    max_iter, time_limit : int, float
        Bounds on minimizer steps and wall time (s), both phases together.
    mesh : (points, triangles), optional
        Reference mesh (default: the planar solver's mesh with the budget of ``resolution``): the quarter
        [0, L̃/2] × [0, ½] for ``symmetry="quarter"`` (its :func:`mirror_quarter` image is the full mesh),
        the full sheet for ``symmetry="none"``.
    """
    t_start = time.perf_counter()
    if scene.state != "tension_field":
        raise ValueError(f"solvers.dmesh.tension_field solves state 'tension_field', got {scene.state!r}")
    if symmetry not in ("quarter", "none"):
        raise ValueError(f"symmetry must be 'quarter' or 'none', got {symmetry!r}")
    if start not in ("continuation", "random"):
        raise ValueError(f"start must be 'continuation' or 'random', got {start!r}")
    coarse: Solution | None = None
    coarse_res = coarser_foldable(resolution, scene.L) if start == "continuation" else None
    if coarse_res is not None:
        coarse = solve_tension_field(scene, coarse_res, symmetry=symmetry, zeta_parity=zeta_parity,
                                     start="continuation", amplitude=amplitude, rtol=rtol, nc_rtol=nc_rtol,
                                     max_iter=max_iter, time_limit=time_limit)
        if not (coarse.meta.converged and coarse.meta.extra["folded"]):
            coarse = None
    t_coarse = time.perf_counter() - t_start
    n_budget = resolution.n_triangles(scene.L)
    h = resolution.h(scene.L)
    force_scale = 2.0 * scene.T
    kappa = nc_rtol * scene.T / h**2
    opts = {"force_scale": force_scale, "nc_tol": kappa, "nc_length": 0.05 * h * np.sqrt(scene.T),
            "rtol": rtol, "seed": scene.seed}
    check: dict | None = None
    phases: list[NCNewtonResult] = []
    if symmetry == "quarter":
        pq, tq = mesh if mesh is not None else planar_mesh(scene.L, n_budget, symmetric=True)
        pts, tri = mirror_quarter(pq, tq)
        src, fx, fy = mirror_quarter_sources(pq)
        reduced = build_quarter_problem(pq, tq, scene, zeta_parity)
        problem = build_tension_field_problem(pts, tri, scene)
        q0, U_plane, planar = _start(reduced, scene, resolution, (pq, tq), amplitude, symmetric=True)
        if coarse is not None:
            q0 = _prolong(reduced, q0, coarse)
        res = nc_newton_minimize(reduced.enthalpy, reduced.gradient, reduced.hessians, q0, reduced.mass,
                                 max_iter=max_iter, time_limit=max(time_limit - t_coarse, 1.0), **opts)
        phases.append(res)
        q = problem.unknowns(expand_quarter(reduced.displacement(res.q), src, fx, fy, zeta_parity))
        check = full_space_check(problem, q, kappa, scene.seed,
                                 sectors=sector_bases(problem, src, fx, fy, zeta_parity) if sector_check else None)
        converged = bool(res.converged and check["stable"] and check["residual"] <= rtol)
        if res.converged and not check["stable"]:
            # NOTE: a symmetric critical point that is unstable to a non-symmetric mode: the symmetric
            # answer is not a local minimum of the full problem, so continue there (honest, slow).
            left = time_limit - (time.perf_counter() - t_start)
            res2 = nc_newton_minimize(problem.enthalpy, problem.gradient, problem.hessians, q, problem.mass,
                                      max_iter=max(max_iter - res.iterations, 1), time_limit=max(left, 1.0),
                                      **opts)
            phases.append(res2)
            q = res2.q
            converged = bool(res2.converged)
        n_dofs_solved = reduced.n_unknowns
    else:
        pts, tri = mesh if mesh is not None else planar_mesh(scene.L, n_budget, symmetric=False)
        problem = build_tension_field_problem(pts, tri, scene)
        q0, U_plane, planar = _start(problem, scene, resolution, (pts, tri), amplitude, symmetric=False)
        if coarse is not None:
            q0 = _prolong(problem, q0, coarse)
        res = nc_newton_minimize(problem.enthalpy, problem.gradient, problem.hessians, q0, problem.mass,
                                 max_iter=max_iter, time_limit=max(time_limit - t_coarse, 1.0), **opts)
        phases.append(res)
        q = res.q
        converged = bool(res.converged)
        n_dofs_solved = problem.n_unknowns
    last = phases[-1]
    history = [hh for ph in phases for hh in ph.history]
    timings: dict[str, float] = {}
    for ph in phases:
        for k, v in ph.timings.items():
            timings[k] = timings.get(k, 0.0) + v
    if check is not None:
        timings["full_space_check"] = check["wall"]
    t = time.perf_counter()
    u = problem.displacement(q)
    ref = problem.ref
    S = second_piola_kirchhoff(ref, u, Y_MODULUS, scene.nu)
    S3 = np.column_stack([S[:, 0, 0], S[:, 1, 1], S[:, 0, 1]])
    Sv = vertex_average(ref.n_vertices, ref.triangles, ref.area, S3)
    mean = 0.5 * (S3[:, 0] + S3[:, 1])
    s_min = mean - np.sqrt((0.5 * (S3[:, 0] - S3[:, 1])) ** 2 + S3[:, 2] ** 2)
    locator = TriangleLocator.build(ref.points, ref.triangles)
    U3 = u.copy()

    def sample_stress(x: np.ndarray, y: np.ndarray) -> np.ndarray:
        return locator.interpolate(Sv, np.asarray(x, float).ravel(), np.asarray(y, float).ravel())

    def sample_displacement(x: np.ndarray, y: np.ndarray) -> np.ndarray:
        return locator.interpolate(U3, np.asarray(x, float).ravel(), np.asarray(y, float).ravel())

    w_arc, w_eq9 = confinement_density(ref, u)
    X = ref.points
    top = np.flatnonzero(np.abs(X[:, 1] - 0.5) < 1e-9)
    bot = np.flatnonzero(np.abs(X[:, 1] + 0.5) < 1e-9)
    sel_t, sel_b = top[np.abs(X[top, 0]) <= 0.5 * SLAB], bot[np.abs(X[bot, 0]) <= 0.5 * SLAB]
    delta_center = float(u[sel_b, 1].mean() - u[sel_t, 1].mean())
    xs, phi2_x = _slab_profile(ref, w_arc, scene.L, SLAB)
    area_w = ref.area / ref.area.sum()
    energy_full = problem.enthalpy(q)  # the full-sheet enthalpy of the reported (expanded) state
    residual_full = float(np.linalg.norm(problem.gradient(q))) / force_scale
    realized = problem.reaction_tension(q)
    t_post = time.perf_counter() - t
    meta = SolveMeta(
        solver="dmesh",
        converged=converged,
        iterations=int(sum(ph.iterations for ph in phases)),
        residual=residual_full,
        n_dofs=int(problem.n_unknowns),
        wall_time=time.perf_counter() - t_start,
        message=last.message if check is None or len(phases) > 1 or check["stable"]
        else last.message + f"; full-space check: λ_min = {check['lambda_min']:.3e} < −κ",
        extra={
            "domain": "full",
            "symmetry": symmetry,
            "zeta_parity": tuple(zeta_parity) if symmetry == "quarter" else None,
            "n_dofs_solved": int(n_dofs_solved),
            # λ_min over all full-sheet unknowns at the expanded symmetric state (quarter mode), and whether
            # the full-sheet continuation was needed because it was < −κ
            "full_space_check": check,
            "full_continuation": len(phases) > 1,
            "start": "continuation" if coarse is not None else "random",
            "start_from": coarse.resolution.key() if coarse is not None else None,
            "start_wall": t_coarse,
            "n_triangles_mesh": int(ref.n_triangles),
            "n_triangles_budget": int(n_budget),
            "criterion": "||grad U||_2 <= rtol * 2 T W and lambda_min(K, M) >= -nc_rtol T / h^2",
            "rtol": rtol,
            "nc_tol": nc_rtol * scene.T / h**2,
            # the last λ_min: full-space check (quarter mode without continuation) or the minimizer's own
            "lambda_min": check["lambda_min"] if check is not None and len(phases) == 1 else last.lambda_min,
            "lambda_min_solved_space": last.lambda_min,
            "n_negative_curvature_steps": int(sum(ph.n_nc_steps for ph in phases)),
            "stress_measure": "second Piola-Kirchhoff S = C:E (per flat facet)",
            "energy_history": [hh["energy"] for hh in history],
            "step_kinds": [hh["kind"] for hh in history],
            "timings": {**timings, "post": t_post},
            "U_plane": U_plane,
            "planar_converged": bool(planar.meta.converged),
            "perturbation_amplitude": amplitude,
            # NOTE: on a mesh too coarse to resolve folds with k_y/k_x > (σ_xx/|σ_yy|)^½ the planar state is
            # a genuine local minimum of the discrete energy and the solve returns it (folded = False).
            "folded": bool(np.abs(u[:, 2]).max() > 10.0 * max(amplitude, 1e-3) * h),
        },
    )
    return Solution(
        scene=scene,
        resolution=resolution,
        meta=meta,
        points=X.copy(),
        triangles=ref.triangles.copy(),
        sample_stress=sample_stress,
        sample_displacement=sample_displacement,
        energy=float(energy_full),
        realized_tension=realized,
        reference_planar_energy=float(U_plane),
        confinement=lambda x: _slab_average_at(ref, w_arc, SLAB, x),
        diagnostics={
            "phi2_direct_center": _center_average(ref, w_arc, SLAB),
            "phi2_eq9_center": _center_average(ref, w_eq9, SLAB),
            "delta_center": delta_center,
            "slaving_center": delta_center - scene.nu * scene.T,
            "min_principal_stress_over_T": float(s_min.min() / scene.T),
            "mean_abs_compression_over_T": float(np.sum(area_w * np.maximum(-s_min, 0.0)) / scene.T),
            "U_plane": U_plane,
            "grip_displacement": problem.grip(q),
            "max_abs_zeta": float(np.abs(u[:, 2]).max()),
        },
        profiles={"phi2_direct": (xs, phi2_x)},
    )


def solve(scene: Scene, resolution: Resolution) -> Solution:
    """Tension-field (ε = 0) state on the 3D dmesh (quarter-sheet solve on the mirror-symmetric subspace,
    full-space stability check, mesh continuation; the Solution is on the full sheet); see
    :func:`solve_tension_field`."""
    return solve_tension_field(scene, resolution)
