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
No symmetry reduction: folds break the mirror symmetries (the reference mesh itself is the mirror image
of the planar solver's quarter mesh, so U_plane on the same mesh is an exact comparison).

Minimization: :func:`solvers.dmesh.tft_minimize.nc_newton_minimize` (Newton with the PSD tension-field
Hessian + regularization, Armijo line search, LOBPCG negative-curvature steps; converged iff
‖∇U‖₂ ≤ rtol·2TW and λ_min ≥ −κ).  Start: the planar solution (:mod:`solvers.dmesh.planar`, full mesh)
plus ζ₀ = a₀ h ξ, ξ uniform in [−1, 1] per interior vertex (``scene.seed``).

Reported fields
---------------
* ``sample_stress``: the second Piola–Kirchhoff stress S (Eq. S2) per triangle, area-averaged to vertices
  and interpolated linearly (as :mod:`solvers.dmesh.planar`).  NOTE: with mesh-scale folds S is the stress
  of each flat facet, referred to the reference configuration — the macroscale TFT stress is its average.
* ``sample_displacement``: vertex (u_x, u_y, ζ), interpolated; (u_x, u_y) is the displacement of the
  planar projection (Δ̃, Eq. 10, uses u_y at the free edges); ζ is mesh-scale rough.
* ``scalars["phi2_direct_center"]``: Φ²(0), the excess transverse arclength wasted by the folds (Eq. 9 and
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

from solvers.api import Resolution, Scene, SolveMeta, Solution
from solvers.dmesh.mesh import TriangleLocator, vertex_average
from solvers.dmesh.planar import planar_mesh, solve_planar
from solvers.dmesh.stretching import (
    ReferenceTriangles,
    displacement_gradient,
    reference_triangles,
    second_piola_kirchhoff,
    stretching_energy,
    stretching_gradient,
)
from solvers.dmesh.tft_hessian import ReducedAssembler, element_hessians
from solvers.dmesh.tft_minimize import NCNewtonResult, nc_newton_minimize

__all__ = [
    "TensionFieldProblem",
    "build_tension_field_problem",
    "confinement_density",
    "solve_tension_field",
    "solve",
]

Y_MODULUS = 1.0
#: Slab width (units of W) of the x-averages of Φ²(x) and Δ̃(x).
SLAB = 0.1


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

    @property
    def n_unknowns(self) -> int:
        return int(self.P.shape[1])

    def displacement(self, q: np.ndarray) -> np.ndarray:
        """Vertex displacements (n, 3) = (u_x, u_y, ζ)."""
        return (self.u_bc + self.P @ q).reshape(-1, 3)

    def unknowns(self, u: np.ndarray) -> np.ndarray:
        """q from a displacement (n, 3) satisfying the constraints (inverse of :meth:`displacement`)."""
        flat = np.asarray(u, float).ravel()
        q = flat[self.free]
        if self.loading == "load":
            q = np.append(q, flat[3 * self.right_clamp[0]])
        return q

    def grip(self, q: np.ndarray) -> float:
        return float(q[-1]) if self.loading == "load" else 0.5 * self.T * self.L

    def enthalpy(self, q: np.ndarray) -> float:
        """U = E_s − 2TW a (load) or E_s (displacement), units of Y W²."""
        e = stretching_energy(self.ref, self.displacement(q), Y_MODULUS, self.nu)
        return e - self.work_rate * q[-1] if self.loading == "load" else e

    def gradient(self, q: np.ndarray) -> np.ndarray:
        g = self.PT @ stretching_gradient(self.ref, self.displacement(q), Y_MODULUS, self.nu).ravel()
        if self.loading == "load":
            g[-1] -= self.work_rate
        return g

    def hessians(self, q: np.ndarray) -> tuple[sp.csr_matrix, sp.csr_matrix]:
        """(K, K⁺) restricted to the unknowns (Eq. H1, H2 of :mod:`solvers.dmesh.tft_hessian`)."""
        Ke, Kpe = element_hessians(self.ref, self.displacement(q), Y_MODULUS, self.nu)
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
    tol = 1e-9
    right = np.flatnonzero(np.abs(X[:, 0] - 0.5 * L) < tol)
    left = np.flatnonzero(np.abs(X[:, 0] + 0.5 * L) < tol)
    fixed = np.zeros(3 * n, dtype=bool)
    u_bc = np.zeros(3 * n)
    grip_rows, grip_vals = [], []
    for verts, sign in ((right, 1.0), (left, -1.0)):
        fixed[3 * verts] = True
        fixed[3 * verts + 2] = True  # ζ = 0 at the clamps
        if scene.loading == "displacement":
            u_bc[3 * verts] = sign * 0.5 * T * L
        else:
            grip_rows.append(3 * verts)
            grip_vals.append(np.full(verts.size, sign))
        if scene.clamp == "clamped":
            fixed[3 * verts + 1] = True
        else:
            fixed[3 * verts[np.abs(X[verts, 1]) < tol] + 1] = True
    free = np.flatnonzero(~fixed)
    rows, cols, vals = [free], [np.arange(free.size)], [np.ones(free.size)]
    n_q = free.size
    if scene.loading == "load":
        gr = np.concatenate(grip_rows)
        rows.append(gr)
        cols.append(np.full(gr.size, n_q))
        vals.append(np.concatenate(grip_vals))
        n_q += 1
    P = sp.csr_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(3 * n, n_q))
    vmass = np.bincount(ref.triangles.ravel(), weights=np.repeat(ref.area / 3.0, 3), minlength=n)
    mass = P.T @ np.repeat(vmass, 3)
    return TensionFieldProblem(
        ref=ref, L=L, nu=scene.nu, T=T, loading=scene.loading, clamp=scene.clamp, P=P, PT=P.T.tocsr(),
        u_bc=u_bc, free=free, work_rate=2.0 * T if scene.loading == "load" else 0.0, mass=np.asarray(mass),
        right_clamp=right, left_clamp=left, assembler=ReducedAssembler(ref.triangles, P),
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


def _center_average(ref: ReferenceTriangles, w: np.ndarray, slab: float) -> float:
    xc = ref.points[ref.triangles, 0].mean(axis=1)
    sel = np.abs(xc) <= 0.5 * slab
    return float(np.sum(ref.area[sel] * w[sel]) / (np.sum(ref.area[sel])))


def _start(problem: TensionFieldProblem, scene: Scene, resolution: Resolution, mesh, amplitude: float,
           ) -> tuple[np.ndarray, float, Solution]:
    """Planar solution on the same full mesh, plus the seeded out-of-plane perturbation."""
    planar = solve_planar(scene.replace(state="planar", eps=0.0), resolution, symmetric=False, mesh=mesh)
    X = problem.ref.points
    u = planar.sample_displacement(X[:, 0], X[:, 1]).T.copy()
    u[:, 2] = 0.0
    h = resolution.h(scene.L)
    rng = np.random.default_rng(scene.seed)
    xi = rng.uniform(-1.0, 1.0, size=X.shape[0])
    u[:, 2] = amplitude * h * xi
    u[problem.right_clamp, 2] = 0.0
    u[problem.left_clamp, 2] = 0.0
    return problem.unknowns(u), float(planar.energy), planar


def solve_tension_field(
    scene: Scene,
    resolution: Resolution,
    *,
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
    amplitude : float
        a₀: perturbation ζ₀ = a₀ h ξ (h the nominal mesh size); 0 starts exactly at the planar saddle.
    rtol : float
        Gradient criterion ‖∇U‖₂ ≤ rtol · 2 T̃ W (the total clamp force).
    nc_rtol : float
        κ = nc_rtol · T̃ / h²: the negative curvature (mass-weighted, units Y/W²) below which the state
        counts as a local minimum.  At the planar saddle λ_min ≈ σ_yy,min (π/h)² ≈ −5·10⁻³ T̃ (π/h)².
    max_iter, time_limit : int, float
        Bounds on minimizer steps and wall time (s).
    mesh : (points, triangles), optional
        Full-sheet reference mesh (default: the mirrored planar mesh with the budget of ``resolution``).
    """
    t_start = time.perf_counter()
    if scene.state != "tension_field":
        raise ValueError(f"solvers.dmesh.tension_field solves state 'tension_field', got {scene.state!r}")
    n_budget = resolution.n_triangles(scene.L)
    pts, tri = mesh if mesh is not None else planar_mesh(scene.L, n_budget, symmetric=False)
    problem = build_tension_field_problem(pts, tri, scene)
    q0, U_plane, planar = _start(problem, scene, resolution, (pts, tri), amplitude)
    h = resolution.h(scene.L)
    force_scale = 2.0 * scene.T
    res: NCNewtonResult = nc_newton_minimize(
        problem.enthalpy, problem.gradient, problem.hessians, q0, problem.mass,
        force_scale=force_scale, nc_tol=nc_rtol * scene.T / h**2, nc_length=0.05 * h * np.sqrt(scene.T),
        rtol=rtol, max_iter=max_iter, time_limit=time_limit, seed=scene.seed,
    )
    t = time.perf_counter()
    q = res.q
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
    energy_full = res.energy
    realized = problem.reaction_tension(q)
    t_post = time.perf_counter() - t
    meta = SolveMeta(
        solver="dmesh",
        converged=bool(res.converged),
        iterations=int(res.iterations),
        residual=float(res.residual),
        n_dofs=int(problem.n_unknowns),
        wall_time=time.perf_counter() - t_start,
        message=res.message,
        extra={
            "domain": "full",
            "n_triangles_mesh": int(ref.n_triangles),
            "n_triangles_budget": int(n_budget),
            "criterion": "||grad U||_2 <= rtol * 2 T W and lambda_min(K, M) >= -nc_rtol T / h^2",
            "rtol": rtol,
            "nc_tol": nc_rtol * scene.T / h**2,
            "lambda_min": res.lambda_min,
            "n_negative_curvature_steps": res.n_nc_steps,
            "stress_measure": "second Piola-Kirchhoff S = C:E (per flat facet)",
            "energy_history": [hh["energy"] for hh in res.history],
            "step_kinds": [hh["kind"] for hh in res.history],
            "timings": {**res.timings, "post": t_post},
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
        scalars={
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
    """Tension-field (ε = 0) state on the full-sheet 3D dmesh; see :func:`solve_tension_field`."""
    return solve_tension_field(scene, resolution)
