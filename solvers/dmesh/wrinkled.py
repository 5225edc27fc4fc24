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
:mod:`solvers.dmesh.tension_field.minimize` with the exact Hessian K = K_s + K_b (``hessian="exact"``; μ-regularized
where indefinite) and negative-curvature steps, so a saddle is never accepted by the gradient alone.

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
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import scipy.sparse as sp

from solvers.api import Branch, MinimumCertificate, Resolution, Scene, Solution, SolveMeta, start_wavenumber
from solvers.dmesh.bending import bending_gradient, bending_stencil
from solvers.dmesh.buckling import buckling_spectrum
from solvers.dmesh.eigen import inertia
from solvers.dmesh.mesh import TriangleLocator, mirror_quarter, mirror_quarter_sources, vertex_average
from solvers.dmesh.planar import planar_mesh, solve_planar
from solvers.dmesh.sheet_energy import SheetEnergy, sheet_energy
from solvers.dmesh.stretching import reference_triangles, second_piola_kirchhoff
from solvers.dmesh.symmetry import expansion_matrix, sector_bases, x_mirror_basis
from solvers.dmesh.tension_field import TensionFieldProblem, build_quarter_problem, build_tension_field_problem
from solvers.dmesh.tension_field.minimize import SPDFactor, nc_newton_minimize, second_order_check

__all__ = ["ROWS_NEEDED", "WrinkledProblem", "build_wrinkled_problem", "certify", "count_negative", "solve", "solve_wrinkled"]

#: Rows per wavelength (λ/h_across, λ the full period) that λ, A and U need for 1 %.  Measured by the
#: three-level study ci 0, +1, +2 at ε/ε_c = 0.2 (T̃ = 0.01, L̃ = 8; benchmarks/RESULTS_wrinkled_dmesh.md §5,
#: all levels certified): at 3.9, 9.0, 18.1 rows, λ is off the finest by 13.8 %, 0.8 %; U_plane − U by
#: 4.4 %, 1.3 % (observed order 1.2, so ≈ 1 % error left at 18 rows); A by 11 %, 4.4 % (not monotone: the
#: lowest branch switches y-parity).  λ needs ≈ 9 rows, U and A ≈ 18–20: 20.
ROWS_NEEDED = 20.0
#: Coarsest nominal mesh size (units of W) used as a continuation level: ci 0 (h = 0.041 at L̃ = 8) is,
#: ci −1 (h = 0.083: under 2 rows per wavelength at ε/ε_c ≤ 0.2) is not.
CONTINUATION_H = 0.045


@dataclass
class WrinkledProblem:
    """One parity class on one mesh: the quarter problem (constraints, grip, mass) and U on S1.

    ``quarter`` holds the constraints and unknowns (q = scaled free quarter dofs, [grip]); ``energy`` the
    full-sheet enthalpy U(q) evaluated on the quarter's triangles of the full mesh.
    """

    scene: Scene
    parity: tuple[int, int]
    quarter: TensionFieldProblem
    energy: SheetEnergy
    points: np.ndarray
    triangles: np.ndarray
    source: np.ndarray
    flip_x: np.ndarray
    flip_y: np.ndarray
    n_quarter_vertices: int

    def hessians(self, q: np.ndarray, mode: str = "exact") -> tuple[sp.csr_matrix, sp.csr_matrix]:
        """(K, K_mod): K = K_s + K_b exact; K_mod = K ("exact") or K_s⁺ + K_b ("tension_field")."""
        Ks, Ksp, Kb = self.energy.hessians(q)
        K = (Ks + Kb).tocsr()
        return K, (K if mode == "exact" else (Ksp + Kb).tocsr())


def build_wrinkled_problem(pq: np.ndarray, tq: np.ndarray, scene: Scene, parity: tuple[int, int],
                           stencil: Any = None) -> WrinkledProblem:
    """The problem of parity ``parity`` = (p_x, p_y) on the quarter mesh (pq, tq) (its mirror is the sheet)."""
    quarter = build_quarter_problem(pq, tq, scene, parity)
    pts, tri = mirror_quarter(pq, tq)
    src, fx, fy = mirror_quarter_sources(pq)
    if stencil is None:
        stencil = bending_stencil(pts, tri, (-0.5 * scene.L, 0.5 * scene.L))
    D = expansion_matrix(src, fx, fy, parity)
    A = (D @ quarter.P).tocsr()
    c = D @ quarter.u_bc
    en = sheet_energy(pts, tri, np.arange(tq.shape[0]), stencil, A, c, scene.nu, scene.bending_modulus,
                      4.0, quarter.work_rate)
    return WrinkledProblem(scene, tuple(parity), quarter, en, pts, tri, src, fx, fy, int(pq.shape[0]))


def count_negative(K: sp.spmatrix) -> tuple[int, bool]:
    """Number of non-positive eigenvalues of the symmetric K by inertia, and whether the count is reliable.

    A supernodal Cholesky that succeeds proves K positive definite (0, reliable).  Otherwise the signs of D
    of an LDLᵀ without pivoting (Sylvester): CHOLMOD's simplicial LDLᵀ if installed, else SuperLU
    (:func:`solvers.dmesh.eigen.inertia`); reliable if a solve with it has a small residual.
    """
    try:
        SPDFactor(strict=True).factor(K)
        return 0, True
    except np.linalg.LinAlgError:
        pass
    try:
        from sksparse.cholmod import cholesky  # optional dependency
    except Exception:  # pragma: no cover - depends on the environment
        _, nneg, nzero, ok = inertia(K)
        return int(nneg + nzero), bool(ok)
    Kc = sp.csc_matrix(K)
    f = cholesky(Kc, mode="simplicial")
    d = f.D()
    b = np.random.default_rng(0).standard_normal(Kc.shape[0])
    res = float(np.linalg.norm(Kc @ f(b) - b) / np.linalg.norm(b))
    return int(np.sum(d <= 0.0)), bool(np.all(np.isfinite(d)) and res < 1e-6)


def certify(prob: WrinkledProblem, q: np.ndarray, rtol: float, stencil: Any) -> dict[str, Any]:
    """Full-space certificate at the expanded state of ``q``: gradient over all unknowns and the inertia
    of the constrained full-sheet Hessian, sector by sector (see the module docstring)."""
    t0 = time.perf_counter()
    scene = prob.scene
    u = prob.energy.displacement(q)
    full = build_tension_field_problem(prob.points, prob.triangles, scene)
    qf = full.unknowns(u)
    g = full.gradient(qf) + full.PT @ bending_gradient(stencil, u, scene.bending_modulus, scene.nu).ravel()
    gnorm = float(np.linalg.norm(g)) / (2.0 * scene.T)
    sectors = sector_bases(full, prob.source, prob.flip_x, prob.flip_y, prob.parity)
    per: dict[str, int] = {}
    reliable = True
    faces = np.arange(prob.energy.ref.n_triangles)
    for name, R in sectors.items():
        As = (full.P @ R).tocsr()
        # the state enters through c; the Hessian is evaluated at q = 0 of the sector coordinates
        en = sheet_energy(prob.points, prob.triangles, faces, stencil, As, u.ravel(), scene.nu,
                          scene.bending_modulus, 4.0, 0.0)
        Ks, _, Kb = en.hessians(np.zeros(As.shape[1]))
        K = (Ks + Kb).tocsc()
        per[name], ok = count_negative(K)
        reliable &= ok
    n_neg = int(sum(per.values()))
    return {"gradient_norm": gnorm, "n_negative": n_neg, "per_sector": per, "inertia_reliable": reliable,
            "certified": bool(gnorm <= rtol and n_neg == 0 and reliable), "wall": time.perf_counter() - t0}


@dataclass
class HalfProblem:
    """The x-mirror-symmetric subspace (u_x odd, u_y even, ζ even in x; no symmetry in y) of the full sheet:
    the sectors "++" ⊕ "+-" of :func:`solvers.dmesh.symmetry.sector_bases`, energy on the x ≥ 0 triangles
    × 2.  Used where a quarter minimum is a saddle only to y-asymmetric perturbations (the wrinkle pattern's
    phase across the width is nearly free, so the y-even and y-odd minima can both be saddles of it)."""

    scene: Scene
    parity: tuple[int, int]
    energy: SheetEnergy
    mass: np.ndarray
    R: sp.csr_matrix
    R_odd: sp.csr_matrix
    full: TensionFieldProblem
    faces: np.ndarray
    points: np.ndarray
    triangles: np.ndarray

    def hessians(self, q: np.ndarray, mode: str = "exact") -> tuple[sp.csr_matrix, sp.csr_matrix]:
        Ks, Ksp, Kb = self.energy.hessians(q)
        K = (Ks + Kb).tocsr()
        return K, (K if mode == "exact" else (Ksp + Kb).tocsr())


def build_half_problem(prob: WrinkledProblem, stencil: Any) -> HalfProblem:
    """:class:`HalfProblem` on the mesh of ``prob``."""
    scene = prob.scene
    full = build_tension_field_problem(prob.points, prob.triangles, scene)
    R = x_mirror_basis(full, prob.source, prob.flip_x, prob.flip_y, +1)  # the grip is its last column
    R_odd = x_mirror_basis(full, prob.source, prob.flip_x, prob.flip_y, -1)
    cen = prob.points[prob.triangles, 0].mean(axis=1)
    faces = np.flatnonzero(cen > 0.0)
    en = sheet_energy(prob.points, prob.triangles, faces, stencil, (full.P @ R).tocsr(), full.u_bc, scene.nu,
                      scene.bending_modulus, 2.0, full.work_rate)
    mass = np.asarray(R.multiply(R).T @ full.mass).ravel()
    return HalfProblem(scene, (1, 0), en, mass, R, R_odd, full, faces, prob.points, prob.triangles)


def certify_half(half: HalfProblem, q: np.ndarray, rtol: float, stencil: Any) -> dict[str, Any]:
    """Full-space certificate of an x-symmetric state: gradient over all unknowns, inertia of the x-even
    block (the solve's own space) and of the x-odd block (exact block diagonalization by the x mirror)."""
    t0 = time.perf_counter()
    scene = half.scene
    u = half.energy.displacement(q)
    full = half.full
    g = full.gradient(full.unknowns(u)) + full.PT @ bending_gradient(stencil, u, scene.bending_modulus,
                                                                       scene.nu).ravel()
    gnorm = float(np.linalg.norm(g)) / (2.0 * scene.T)
    per: dict[str, int] = {}
    K, _ = half.hessians(q)
    per["x-even"], ok1 = count_negative(K.tocsc())
    en = sheet_energy(half.points, half.triangles, half.faces, stencil, (full.P @ half.R_odd).tocsr(), u.ravel(),
                      scene.nu, scene.bending_modulus, 2.0, 0.0)
    Ks, _, Kb = en.hessians(np.zeros(half.R_odd.shape[1]))
    per["x-odd"], ok2 = count_negative((Ks + Kb).tocsc())
    n_neg = int(sum(per.values()))
    reliable = bool(ok1 and ok2)
    return {"gradient_norm": gnorm, "n_negative": n_neg, "per_sector": per, "inertia_reliable": reliable,
            "certified": bool(gnorm <= rtol and n_neg == 0 and reliable), "wall": time.perf_counter() - t0}


def _solve_half(prob: WrinkledProblem, r: "ParityResult", scene: Scene, resolution: Resolution, stencil: Any, *,
                rtol: float, nc_rtol: float, max_iter: int, time_limit: float, hessian: str
                ) -> tuple[HalfProblem, "ParityResult"]:
    """Continue a quarter saddle (negative only in the y-asymmetric sector) on the half sheet."""
    t0 = time.perf_counter()
    half = build_half_problem(prob, stencil)
    u = prob.energy.displacement(r.q)
    q0 = half.R.T @ half.full.unknowns(u)
    h = resolution.h(scene.L)
    en = half.energy
    # NOTE: the quarter state is a saddle by an exact inertia count, but its negative curvature can be far
    # below the minimizer's κ (the pattern's phase across the width is almost free): follow any negative
    # curvature here (κ 10⁶ × smaller), the certificate decides.
    res = nc_newton_minimize(en.energy, en.gradient, lambda q: half.hessians(q, hessian), q0, half.mass,
                             force_scale=2.0 * scene.T, nc_tol=1e-6 * nc_rtol * scene.T / h**2,
                             nc_length=0.05 * h * np.sqrt(scene.T), rtol=rtol, max_iter=max_iter,
                             time_limit=time_limit, seed=scene.seed, strict_spd=True)
    iters, history, timings = res.iterations, list(res.history), dict(res.timings)
    cert = certify_half(half, res.q, rtol, stencil) if res.converged else None
    for _ in range(3):
        # the minimizer's LOBPCG can miss a negative curvature that the inertia count sees: find that
        # eigenvector by shift-invert inside an inertia bracket, step along it, and minimize again
        if cert is None or cert["certified"] or cert["per_sector"].get("x-even", 0) == 0:
            break
        left = time_limit - (time.perf_counter() - t0)
        d = _negative_direction(half.hessians(res.q)[0], half.mass)
        if d is None or left <= 1.0:
            break
        g = en.gradient(res.q)
        d = -d if float(g @ d) > 0 else d
        alpha = _ray_minimum(en.energy, res.q, d / float(np.max(np.abs(d))), 1e-3 * h)
        if alpha == 0.0:
            break
        res = nc_newton_minimize(en.energy, en.gradient, lambda q: half.hessians(q, hessian),
                                 res.q + alpha * d / float(np.max(np.abs(d))), half.mass, force_scale=2.0 * scene.T,
                                 nc_tol=1e-6 * nc_rtol * scene.T / h**2, nc_length=0.05 * h * np.sqrt(scene.T),
                                 rtol=rtol, max_iter=max_iter, time_limit=left, seed=scene.seed, strict_spd=True)
        iters += res.iterations
        history += list(res.history)
        cert = certify_half(half, res.q, rtol, stencil) if res.converged else None
    if cert is None:
        cert = {"gradient_norm": float(res.residual), "n_negative": -1, "per_sector": {}, "inertia_reliable": False,
                "certified": False, "wall": 0.0}
    label = f"{r.label}; parity {r.parity} saddle continued on the half sheet (no y-symmetry)"
    return half, ParityResult((1, 0), res.q, float(res.energy), bool(res.converged), int(iters),
                              res.message, label, cert, history, timings, time.perf_counter() - t0)


def _negative_direction(K: sp.spmatrix, mass: np.ndarray) -> np.ndarray | None:
    """Eigenvector of the most negative eigenvalue of K d = λ M d, M = diag(mass), when K has one or
    more negative eigenvalues: s doubles until K + sM is positive definite (Cholesky), a bisection to a
    factor 1.5 leaves λ_min ∈ (−s_hi, −s_lo], and shift-invert Lanczos at σ = −(s_lo + s_hi)/2 returns
    it (it is the eigenvalue nearest σ).  None if no bracket is found."""
    import scipy.sparse.linalg as spla

    Kc = sp.csc_matrix(K)
    M = sp.diags(mass).tocsc()
    scale = float(np.max(np.abs(Kc.diagonal()) / mass))
    s_lo, s_hi = 0.0, 1e-16 * scale
    while not _is_spd(Kc + s_hi * M):
        s_lo, s_hi = s_hi, 2.0 * s_hi
        if s_hi > scale:
            return None
    while s_lo == 0.0 or s_hi / s_lo > 1.5:
        mid = 0.5 * (s_lo + s_hi) if s_lo > 0 else 0.5 * s_hi
        if mid <= 1e-18 * scale:
            break
        if _is_spd(Kc + mid * M):
            s_hi = mid
        else:
            s_lo = mid
    sigma = -0.5 * (s_lo + s_hi)
    try:
        _, V = spla.eigsh(Kc, k=1, M=M, sigma=sigma, which="LM", tol=1e-10)
    except Exception:  # ARPACK failure: no direction (the certificate stays failed)
        return None
    return V[:, 0]


def _is_spd(A: sp.spmatrix) -> bool:
    try:
        SPDFactor(strict=True).factor(A)
        return True
    except np.linalg.LinAlgError:
        return False


def _ray_minimum(energy, q: np.ndarray, d: np.ndarray, a0: float) -> float:
    """α minimizing U(q + α d) on the grid a0·2^k (k ≥ 0), by doubling while U decreases (0 if none)."""
    U0 = energy(q)
    best, U_best = 0.0, U0
    a = a0
    for _ in range(40):
        U = energy(q + a * d)
        if not U < U_best:
            break
        best, U_best = a, U
        a *= 2.0
    return best


def _zeta_unknowns(prob: WrinkledProblem, zeta_quarter: np.ndarray) -> np.ndarray:
    """The direction in q of a ζ field on the quarter vertices (clamps and odd mirror lines dropped)."""
    u = np.zeros((prob.n_quarter_vertices, 3))
    u[:, 2] = zeta_quarter
    d = prob.quarter.unknowns(u)
    if prob.quarter.loading == "load":
        d[-1] = 0.0
    return d


def _seed_direction(prob: WrinkledProblem, scene: Scene, resolution: Resolution, q_plane: np.ndarray,
                    rng: np.random.Generator) -> tuple[np.ndarray | None, str]:
    """Seed direction (in q) for ``scene.start`` and its label; None for noise only."""
    X = prob.points[: prob.n_quarter_vertices]
    k = start_wavenumber(scene.start)
    py = prob.parity[1]
    if k is not None:
        b = np.cos(np.pi * X[:, 0] / scene.L) ** 2
        z = b * (np.cos(2 * np.pi * k * X[:, 1]) if py > 0 else np.sin(2 * np.pi * k * X[:, 1]))
        return _zeta_unknowns(prob, z), f"sine k={k} ({'cos' if py > 0 else 'sin'})"
    if scene.start == "random":
        return None, f"random seed {scene.seed}"
    if scene.start == "threshold":
        n_budget = resolution.n_triangles(scene.L)
        ops, eig, _ = buckling_spectrum(scene.replace(state="buckling", eps=0.0), n_budget)
        nf = prob.points.shape[0]
        sign = np.where(prob.flip_y, float(py), 1.0) * np.where(prob.flip_x, float(prob.parity[0]), 1.0)
        counts = np.bincount(prob.source, minlength=prob.n_quarter_vertices)
        for j in range(eig.values.size):
            Z = np.zeros(nf)
            Z[ops.free] = eig.vectors[:, j]
            zq = np.bincount(prob.source, weights=sign * Z, minlength=prob.n_quarter_vertices) / counts
            proj = float(np.sum((zq[prob.source] * sign) ** 2))
            if proj > 0.5 * float(np.sum(Z * Z)):
                return _zeta_unknowns(prob, zq), f"threshold mode {j} (eps_c mode)"
        return None, "threshold: no eps_c mode in this parity class (noise only)"
    # default: the most unstable direction of the planar state at this ε, in this parity class
    K, Kp = prob.hessians(q_plane, "tension_field")
    lam, d, _ = second_order_check(K, Kp, prob.quarter.mass, rng)
    if lam >= 0.0:
        return None, f"planar state stable in this class (lambda_min = {lam:.3e})"
    if prob.quarter.loading == "load":
        d = d.copy()
    return d, "planar instability mode at this eps"


@dataclass
class ParityResult:
    parity: tuple[int, int]
    q: np.ndarray
    energy: float
    converged: bool
    iterations: int
    message: str
    label: str
    certificate: dict[str, Any]
    history: list[dict] = field(default_factory=list)
    timings: dict[str, float] = field(default_factory=dict)
    wall: float = 0.0


def _solve_parity(prob: WrinkledProblem, scene: Scene, resolution: Resolution, q_plane: np.ndarray,
                  stencil: Any, *, rtol: float, nc_rtol: float, max_iter: int, time_limit: float,
                  hessian: str, q_start: np.ndarray | None = None, start_label: str = "") -> ParityResult:
    t0 = time.perf_counter()
    h = resolution.h(scene.L)
    rng = np.random.default_rng(scene.seed + 1000 * (prob.parity[1] < 0))
    en = prob.energy
    xi = _zeta_unknowns(prob, rng.uniform(-1.0, 1.0, prob.n_quarter_vertices))
    if q_start is not None:
        d, label = None, start_label
    else:
        d, label = _seed_direction(prob, scene, resolution, q_plane, rng)
    q0 = q_plane.copy()
    if q_start is not None:
        zmax = float(np.max(np.abs(en.displacement(q_start)[:, 2])))
        q0 = q_start + 1e-3 * max(zmax, 1e-3 * h) * xi
    elif d is not None:
        dmax = float(np.max(np.abs(d[:-1] if prob.quarter.loading == "load" else d)))
        d = d / dmax
        alpha = _ray_minimum(en.energy, q_plane, d, 1e-3 * h)
        q0 = q_plane + alpha * d + 1e-3 * max(alpha, 1e-3 * h) * xi
    else:
        q0 = q_plane + 1e-3 * h * xi
    kappa = nc_rtol * scene.T / h**2
    res = nc_newton_minimize(en.energy, en.gradient, lambda q: prob.hessians(q, hessian), q0, prob.quarter.mass,
                             force_scale=2.0 * scene.T, nc_tol=kappa, nc_length=0.05 * h * np.sqrt(scene.T),
                             rtol=rtol, max_iter=max_iter, time_limit=time_limit, seed=scene.seed,
                             strict_spd=True)
    cert = certify(prob, res.q, rtol, stencil) if res.converged else {
        "gradient_norm": float(res.residual), "n_negative": -1, "per_sector": {}, "inertia_reliable": False,
        "certified": False, "wall": 0.0}
    return ParityResult(prob.parity, res.q, float(res.energy), bool(res.converged), int(res.iterations),
                        res.message, label, cert, list(res.history), dict(res.timings), time.perf_counter() - t0)


def _center_profile(loc: TriangleLocator, zeta: np.ndarray, n: int = 4001) -> tuple[np.ndarray, np.ndarray]:
    ys = np.linspace(-0.5, 0.5, n)
    return ys, loc.interpolate(zeta, np.zeros_like(ys), ys)[0]


def _pattern_summary(ys: np.ndarray, z: np.ndarray) -> tuple[float, int]:
    """(period, half-waves) of ζ(0, y) for a Branch: the period is 2 × the mean spacing of consecutive
    zero crossings within |y| ≤ ¼ (NaN if fewer than two); half-waves = sign changes + 1 over the width,
    counting only lobes above 1 % of max |ζ|."""
    zmax = float(np.max(np.abs(z)))
    if not zmax > 0.0:
        return float("nan"), 0
    s = np.where(np.abs(z) > 1e-2 * zmax, np.sign(z), 0.0)
    nz = np.flatnonzero(s != 0)
    changes = np.flatnonzero(np.diff(s[nz]) != 0)
    cross = []
    for c in changes:
        i, j = nz[c], nz[c + 1]
        k = i + int(np.flatnonzero(np.sign(z[i:j + 1]) != np.sign(z[i]))[0]) - 1
        cross.append(ys[k] + (ys[k + 1] - ys[k]) * z[k] / (z[k] - z[k + 1]))
    cross = np.array(cross)
    inner = cross[np.abs(cross) <= 0.25]
    period = float(2.0 * np.mean(np.diff(inner))) if inner.size >= 2 else float("nan")
    return period, int(changes.size + 1)


def solve_wrinkled(
    scene: Scene,
    resolution: Resolution,
    *,
    parities: tuple[tuple[int, int], ...] = ((1, 1), (1, -1)),
    rtol: float = 1e-9,
    nc_rtol: float = 1e-7,
    max_iter: int = 400,
    time_limit: float = 1200.0,
    hessian: str = "exact",
    mesh: tuple[np.ndarray, np.ndarray] | None = None,
    continuation: bool = True,
    coarse_resolution: Resolution | None = None,
) -> Solution:
    """Wrinkled state; options beyond :func:`solve` for tests and benchmarks.

    Parameters
    ----------
    parities : tuple of (p_x, p_y)
        ζ parity classes solved (each one a Branch); the lowest certified energy is returned.
    rtol : float
        Gradient criterion ‖∇U‖₂ ≤ rtol · 2T̃W (full-sheet norm), in the solve and in the certificate.
    nc_rtol : float
        κ = nc_rtol · T̃/h² of the minimizer's own negative-curvature test (the certificate is exact inertia).
    max_iter, time_limit : int, float
        Bound on minimizer steps per parity, and on the wall time (s) of each level of the continuation
        (its coarser levels included); a solve that runs out of either reports ``converged=False``.
    hessian : {"exact", "tension_field"}
        Newton matrix: the exact K = K_s + K_b, or K_s⁺ + K_b (stress-clamped; for comparison).
    mesh : (points, triangles), optional
        Quarter mesh [0, L̃/2] × [0, ½] (default: the planar solver's, budget of ``resolution``).
    continuation : bool
        Mesh continuation: solve the next coarser level of the tier first (recursively, down to the
        coarsest level with h ≤ :data:`CONTINUATION_H`) and start each parity from its coarse minimum,
        interpolated, plus the seeded noise; the coarsest level starts from ``scene.start``.
    coarse_resolution : Resolution, optional
        Start from the (continued) solve at this resolution instead of the next coarser level (e.g. for a
        ``mesh`` off the tier grid).
    """
    return _solve_wrinkled(scene, resolution, parities=parities, rtol=rtol, nc_rtol=nc_rtol, max_iter=max_iter,
                           time_limit=time_limit, hessian=hessian, mesh=mesh, continuation=continuation,
                           coarse_resolution=coarse_resolution)[0]


def _coarse_solve(*args, **kwargs):  # a continuation's coarse solves (a benchmark may wrap it to record them)
    return _solve_wrinkled(*args, **kwargs)


def coarser_level(resolution: Resolution, L: float) -> Resolution | None:
    """The next coarser level of the tier if its nominal h ≤ :data:`CONTINUATION_H`, else None."""
    if resolution.level <= -6:
        return None
    c = Resolution(resolution.tier, resolution.level - 1)
    return c if c.h(L) <= CONTINUATION_H else None


def _prolong(prob: WrinkledProblem, coarse: tuple[np.ndarray, np.ndarray, np.ndarray]) -> np.ndarray:
    """q on this mesh from a coarse full-sheet state (points, triangles, u): linear interpolation at the
    quarter's vertices (mesh continuation)."""
    pc, tc, uc = coarse
    X = prob.points[: prob.n_quarter_vertices]
    u = TriangleLocator.build(pc, tc).interpolate(uc, X[:, 0], X[:, 1]).T
    if not np.all(np.isfinite(u)):
        raise RuntimeError("coarse state could not be interpolated at every vertex")
    return prob.quarter.unknowns(u)


def _solve_wrinkled(scene: Scene, resolution: Resolution, *, parities, rtol, nc_rtol, max_iter, time_limit,
                    hessian, mesh, continuation, coarse_resolution=None):
    t_start = time.perf_counter()
    if scene.state != "wrinkled":
        raise ValueError(f"solvers.dmesh.wrinkled solves state 'wrinkled', got {scene.state!r}")
    coarse_states: dict = {}
    coarse_key = None
    coarse_res = coarser_level(resolution, scene.L) if (continuation and mesh is None) else None
    if coarse_resolution is not None:
        coarse_res = coarse_resolution
    if coarse_res is not None:
        csol, cstates = _coarse_solve(scene, coarse_res, parities=parities, rtol=rtol, nc_rtol=nc_rtol,
                                        max_iter=max_iter, time_limit=time_limit, hessian=hessian, mesh=None,
                                        continuation=True)
        coarse_states = {k: v for k, v in cstates.items() if v[3]}  # converged coarse minima only
        coarse_key = coarse_res.key()
    t_coarse = time.perf_counter() - t_start
    n_budget = resolution.n_triangles(scene.L)
    h = resolution.h(scene.L)
    pq, tq = mesh if mesh is not None else planar_mesh(scene.L, n_budget, symmetric=True)
    pts, tri = mirror_quarter(pq, tq)
    stencil = bending_stencil(pts, tri, (-0.5 * scene.L, 0.5 * scene.L))
    planar = solve_planar(scene.replace(state="planar", eps=0.0), resolution, symmetric=True, mesh=(pq, tq))
    u_plane_q = planar.sample_displacement(pq[:, 0], pq[:, 1]).T.copy()
    u_plane_q[:, 2] = 0.0
    t_setup = time.perf_counter() - t_start
    results: list[ParityResult] = []
    problems: dict[tuple[int, int], WrinkledProblem] = {}
    for par in parities:
        prob = build_wrinkled_problem(pq, tq, scene, par, stencil)
        problems[par] = prob
        q_plane = prob.quarter.unknowns(u_plane_q)
        left = time_limit - (time.perf_counter() - t_start)
        q_start = _prolong(prob, coarse_states[par][:3]) if par in coarse_states else None
        label = f"{coarse_states[par][4]}; continued from {coarse_key}" if par in coarse_states else ""
        results.append(_solve_parity(prob, scene, resolution, q_plane, stencil, rtol=rtol, nc_rtol=nc_rtol,
                                     max_iter=max_iter, time_limit=max(left, 1.0), hessian=hessian,
                                     q_start=q_start, start_label=label))
    U_plane = problems[parities[0]].energy.energy(problems[parities[0]].quarter.unknowns(u_plane_q))
    # a quarter minimum that is a saddle only to y-asymmetric perturbations (sector "+-") is continued on
    # the half sheet, where the y-symmetry is not imposed
    saddles = [r for r in results if r.converged and not r.certificate["certified"]
               and r.certificate["inertia_reliable"] and r.certificate["n_negative"] > 0
               and set(k for k, v in r.certificate["per_sector"].items() if v) <= {"+-"}]
    if saddles and not any(r.certificate["certified"] for r in results):
        r0 = min(saddles, key=lambda r: r.energy)
        left = time_limit - (time.perf_counter() - t_start)
        half, rh = _solve_half(problems[r0.parity], r0, scene, resolution, stencil, rtol=rtol, nc_rtol=nc_rtol,
                               max_iter=max_iter, time_limit=max(left, 1.0), hessian=hessian)
        problems[(1, 0)] = half  # type: ignore[assignment]
        results.append(rh)
    certified = [r for r in results if r.certificate["certified"]]
    best = min(certified or results, key=lambda r: r.energy)
    prob = problems[best.parity]
    u = prob.energy.displacement(best.q)
    ref = reference_triangles(pts, tri)
    locator = TriangleLocator.build(pts, tri)
    branches = []
    for r in results:
        ur = problems[r.parity].energy.displacement(r.q)
        period, nw = _pattern_summary(*_center_profile(locator, ur[:, 2]))
        branches.append(Branch(label=f"{r.label}; parity {r.parity}", energy=float(r.energy), wavelength=period,
                               n_wrinkles=nw, certified=bool(r.certificate["certified"]),
                               n_negative=int(r.certificate["n_negative"])))
    S = second_piola_kirchhoff(ref, u, 1.0, scene.nu)
    Sv = vertex_average(ref.n_vertices, ref.triangles, ref.area, np.column_stack([S[:, 0, 0], S[:, 1, 1], S[:, 0, 1]]))
    U3 = u.copy()

    def sample_stress(x: np.ndarray, y: np.ndarray) -> np.ndarray:
        return locator.interpolate(Sv, np.asarray(x, float).ravel(), np.asarray(y, float).ravel())

    def sample_displacement(x: np.ndarray, y: np.ndarray) -> np.ndarray:
        return locator.interpolate(U3, np.asarray(x, float).ravel(), np.asarray(y, float).ravel())

    full = build_tension_field_problem(pts, tri, scene)
    realized = full.reaction_tension(full.unknowns(u))
    c = best.certificate
    cert = MinimumCertificate(
        gradient_norm=float(c["gradient_norm"]), n_negative=int(c["n_negative"]),
        symmetry=(f"quarter, zeta parity {best.parity}; inertia over the 4 mirror sectors of the full sheet"
                  if best.parity[1] else "half (x-mirror only); inertia over the x-even and x-odd blocks"),
        certified=bool(c["certified"]),
        note=f"per sector negative counts {c['per_sector']}; gradient ||grad U||_2/(2T) over all full-sheet unknowns",
    )
    rows = np.unique(np.round(pq[:, 1], 12))
    h_across = float(np.mean(np.diff(rows)))
    if best.certificate["certified"]:
        msg = f"converged and certified (parity {best.parity}: {best.message})"
    elif not best.converged:
        msg = f"not converged: {best.message}"
    else:
        msg = f"minimizer converged but full-space certificate failed: {c}"
    meta = SolveMeta(
        solver="dmesh", converged=bool(best.certificate["certified"]),
        iterations=int(sum(r.iterations for r in results)), residual=float(c["gradient_norm"]),
        n_dofs=int(full.n_unknowns), wall_time=time.perf_counter() - t_start, message=msg,
        extra={
            "parity": best.parity, "start": scene.start, "seed": scene.seed,
            "per_parity": [{"parity": r.parity, "energy": r.energy, "converged": r.converged,
                            "iterations": r.iterations, "message": r.message, "label": r.label,
                            "certificate": r.certificate, "wall": r.wall, "timings": r.timings,
                            "step_kinds": [hh["kind"] for hh in r.history]} for r in results],
            "setup_wall": t_setup, "continued_from": coarse_key, "coarse_wall": t_coarse, "n_triangles_mesh": int(tri.shape[0]), "n_triangles_budget": int(n_budget),
            "n_dofs_solved": int(prob.energy.n_unknowns), "hessian": hessian, "rtol": rtol,
            "stress_measure": "second Piola-Kirchhoff S = C:E (per flat facet)",
        },
    )
    states = {r.parity: (pts, tri, problems[r.parity].energy.displacement(r.q), r.converged, r.label)
              for r in results if r.parity in parities}
    return Solution(
        scene=scene, resolution=resolution, meta=meta, points=pts.copy(), triangles=tri.copy(),
        sample_stress=sample_stress, sample_displacement=sample_displacement, energy=float(best.energy),
        realized_tension=float(realized), reference_planar_energy=float(U_plane), certificate=cert,
        branches=tuple(branches), h_across=h_across, rows_needed=ROWS_NEEDED,
        diagnostics={"grip_displacement": float(best.q[-1]) if scene.loading == "load" else 0.5 * scene.T * scene.L,
                     "zeta_parity_y": float(best.parity[1]),
                     "newton_steps": float(sum(r.iterations for r in results)),
                     "certificate_wall": float(sum(r.certificate["wall"] for r in results))},
    ), states


def solve(scene: Scene, resolution: Resolution) -> Solution:
    """Wrinkled state (0 < ε ≪ ε_c) on the dmesh: both y-parities on the quarter, certified by inertia in
    the full space; see :func:`solve_wrinkled`."""
    return solve_wrinkled(scene, resolution)
