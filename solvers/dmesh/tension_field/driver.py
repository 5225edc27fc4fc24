r"""Driver of the tension-field state: continuation → symmetric solve → full-space check → Solution.

See :mod:`solvers.dmesh.tension_field` for the model, the symmetry reduction and the reported fields.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Any, Callable

import numpy as np
import scipy.sparse as sp

from solvers.api import Resolution, Scene, Solution, SolveMeta, budget_clock
from solvers.dmesh.mesh import TriangleLocator, mirror_quarter, mirror_quarter_sources, vertex_average
from solvers.dmesh.newton import MinimizerResult
from solvers.dmesh.planar import planar_mesh
from solvers.dmesh.stretching import second_piola_kirchhoff
from solvers.dmesh.symmetry import expand_quarter, sector_bases
from solvers.dmesh.tension_field.confinement import midline_measurements
from solvers.dmesh.tension_field.continuation import coarser_foldable, planar_start, prolong
from solvers.dmesh.nc_newton import nc_newton_minimize, second_order_check
from solvers.dmesh.spd_factor import SPDFactor
from solvers.dmesh.sheet_problem import (
    Y_MODULUS,
    TensionFieldProblem,
    build_quarter_problem,
    build_tension_field_problem,
)

__all__ = ["full_space_check", "solve", "solve_tension_field"]


def full_space_check(problem: TensionFieldProblem, q: np.ndarray, nc_tol: float, seed: int,
                     sectors: dict[str, sp.csr_matrix] | None = None) -> dict:
    """Second-order check of a full-sheet state: ‖∇U‖₂/(2T̃W) and whether λ_min(K, M) ≥ −κ over **all**
    unknowns (κ = ``nc_tol``).

    A critical point of the symmetric subspace is a critical point of the full energy (the subspace is
    the fixed-point set of the mirror group: principle of symmetric criticality, Palais 1979), but it can
    be unstable to a non-symmetric perturbation; this check says whether it is.  With ``sectors``
    (:func:`~solvers.dmesh.symmetry.sector_bases`, valid at a mirror-symmetric state) the pencil is
    checked block by block, the four sector pencils (R_sᵀ K R_s, R_sᵀ M R_s); without, as one.

    Per pencil, by inertia first: K + κM positive definite (its supernodal Cholesky exists) ⇔ every
    eigenvalue of K d = λ M d exceeds −κ (Sylvester's law of inertia; M = diag(mass) > 0) — exact, and one
    factorization.  Only where that factorization fails is λ_min computed, by preconditioned LOBPCG
    (:func:`~solvers.dmesh.nc_newton.second_order_check`), for the message and the continuation.  So
    ``lambda_min`` is NaN when every pencil was certified by inertia (``lambda_min_above`` = −κ then).
    """
    t = time.perf_counter()
    g = problem.gradient(q)
    K, Kp = problem.hessians(q)
    rng = np.random.default_rng(seed + 7919)
    if sectors is None:
        blocks = {"full": (K, Kp, problem.mass)}
    else:
        blocks = {}
        for name, R in sectors.items():
            RT = R.T.tocsr()
            Ms = np.asarray(R.multiply(R).T @ problem.mass).ravel()  # Rᵀ M R is diagonal: disjoint columns
            blocks[name] = ((RT @ K @ R).tocsr(), (RT @ Kp @ R).tocsr(), Ms)
    per: dict[str, float] = {}
    residuals: list[float] = []
    certified: dict[str, bool] = {}
    for name, (Ks, Kps, Ms) in blocks.items():
        certified[name] = _above_minus_kappa(Ks, Ms, nc_tol)
        if certified[name]:
            per[name] = math.nan
            continue
        lam_s, _, info = second_order_check(Ks, Kps, Ms, rng)
        per[name] = lam_s
        residuals.append(info["residual"])
    computed = [v for v in per.values() if math.isfinite(v)]
    stable = all(certified.values())
    return {"residual": float(np.linalg.norm(g)) / (2.0 * problem.T),
            "lambda_min": min(computed) if computed else math.nan,
            "lambda_min_above": -nc_tol if stable else None,
            "stable": stable, "method": "inertia (Cholesky of K + κM), LOBPCG where it fails",
            "per_sector": per, "per_sector_certified": certified,
            "eig_residual": max(residuals) if residuals else math.nan, "wall": time.perf_counter() - t}


def _above_minus_kappa(K: sp.spmatrix, mass: np.ndarray, kappa: float) -> bool:
    """λ_min(K, M) > −κ, M = diag(mass): the supernodal Cholesky of K + κM exists (Sylvester)."""
    try:
        SPDFactor(strict=True).factor((K + sp.diags(kappa * mass)).tocsc())
        return True
    except np.linalg.LinAlgError:
        return False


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
        (:func:`~solvers.dmesh.symmetry.sector_bases`, exact at the symmetric state) instead of one full-size
        LOBPCG.
    start : {"continuation", "random"}
        "random": the planar state plus ζ₀ = a₀ h ξ.  "continuation": first solve the next coarser level
        of the tier (recursively, down to the coarsest one with h ≤ FOLD_H, which starts "random") and
        start from it prolonged (:func:`~solvers.dmesh.tension_field.continuation.prolong`) plus the same
        seeded ζ₀; falls back to "random" if no coarser level folds or the coarse solve did not converge or
        fold.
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
        [0, L̃/2] × [0, ½] for ``symmetry="quarter"`` (its :func:`~solvers.dmesh.mesh.mirror_quarter` image is
        the full mesh), the full sheet for ``symmetry="none"``.
    """
    t_start = time.perf_counter()
    c_start = budget_clock()  # time_limit counts CPU seconds of this thread (solvers.api.budget_clock)
    if scene.state != "tension_field":
        raise ValueError(f"solvers.dmesh.tension_field solves state 'tension_field', got {scene.state!r}")
    if symmetry not in ("quarter", "none"):
        raise ValueError(f"symmetry must be 'quarter' or 'none', got {symmetry!r}")
    if start not in ("continuation", "random"):
        raise ValueError(f"start must be 'continuation' or 'random', got {start!r}")
    coarse = _coarse_start(scene, resolution, symmetry=symmetry, zeta_parity=zeta_parity, start=start,
                           amplitude=amplitude, rtol=rtol, nc_rtol=nc_rtol, max_iter=max_iter,
                           time_limit=time_limit)
    t_coarse = budget_clock() - c_start
    h = resolution.h(scene.L)
    kappa = nc_rtol * scene.T / h**2
    minimizer = _Minimizer(
        scene, resolution, coarse, amplitude, max_iter, max(time_limit - t_coarse, 1.0),
        {"force_scale": 2.0 * scene.T, "nc_tol": kappa, "nc_length": 0.05 * h * np.sqrt(scene.T),
         "rtol": rtol, "seed": scene.seed})
    n_budget = resolution.n_triangles(scene.L)
    if symmetry == "quarter":
        pq, tq = mesh if mesh is not None else planar_mesh(scene.L, n_budget, symmetric=True)
        solved = _solve_quarter(scene, minimizer, pq, tq, zeta_parity, kappa, rtol, sector_check,
                                max_iter, lambda: time_limit - (budget_clock() - c_start))
    else:
        pts, tri = mesh if mesh is not None else planar_mesh(scene.L, n_budget, symmetric=False)
        problem = build_tension_field_problem(pts, tri, scene)
        res, U_plane, planar = minimizer.first_phase(problem, (pts, tri), symmetric=False)
        solved = _Solved(problem, res.q, U_plane, planar, [res], None, bool(res.converged),
                         problem.n_unknowns)
    report = _report(scene, solved, symmetry=symmetry, zeta_parity=zeta_parity, coarse=coarse,
                     t_coarse=t_coarse, n_budget=n_budget, rtol=rtol, nc_rtol=nc_rtol, h=h,
                     amplitude=amplitude)
    return _solution(scene, resolution, solved.problem, solved.q, solved.U_plane, report, amplitude, h,
                     t_start)


def _coarse_start(scene: Scene, resolution: Resolution, *, symmetry: str, zeta_parity: tuple[int, int],
                  start: str, amplitude: float, rtol: float, nc_rtol: float, max_iter: int, time_limit: float
                  ) -> Solution | None:
    """The converged, folded solve of the next coarser foldable level (``start="continuation"``), the
    start of this level; None where there is none (then the start is the perturbed planar state)."""
    coarse_res = coarser_foldable(resolution, scene.L) if start == "continuation" else None
    if coarse_res is None:
        return None
    coarse = solve_tension_field(scene, coarse_res, symmetry=symmetry, zeta_parity=zeta_parity,
                                 start="continuation", amplitude=amplitude, rtol=rtol, nc_rtol=nc_rtol,
                                 max_iter=max_iter, time_limit=time_limit)
    return coarse if coarse.meta.converged and coarse.meta.extra["folded"] else None


@dataclass(frozen=True)
class _Minimizer:
    """The minimization of one level: its start (perturbed planar state, or the coarse solve prolonged)
    and the negative-curvature Newton method with the level's options."""

    scene: Scene
    resolution: Resolution
    coarse: Solution | None
    amplitude: float
    max_iter: int
    first_seconds: float
    opts: dict[str, Any]

    def minimize(self, problem: TensionFieldProblem, q0: np.ndarray, iterations: int, seconds: float
                 ) -> MinimizerResult:
        return nc_newton_minimize(problem.enthalpy, problem.gradient, problem.hessians, q0, problem.mass,
                                  max_iter=iterations, time_limit=seconds, **self.opts)

    def first_phase(self, problem: TensionFieldProblem, mesh_solved: tuple[np.ndarray, np.ndarray],
                    symmetric: bool) -> tuple[MinimizerResult, float, Solution]:
        """start (perturbed planar state) → prolong (the coarse solve, if any) → minimize."""
        q0, U_plane, planar = planar_start(problem, self.scene, self.resolution, mesh_solved, self.amplitude,
                                           symmetric=symmetric)
        if self.coarse is not None:
            q0 = prolong(problem, q0, self.coarse)
        return self.minimize(problem, q0, self.max_iter, self.first_seconds), U_plane, planar


@dataclass
class _Solved:
    """The minimization's outcome on the full sheet: problem, state, planar reference, the phases (the
    symmetric solve, and the full-sheet continuation if it was needed), the full-space check."""

    problem: TensionFieldProblem
    q: np.ndarray
    U_plane: float
    planar: Solution
    phases: list[MinimizerResult]
    check: dict | None
    converged: bool
    n_dofs_solved: int


def _solve_quarter(scene: Scene, minimizer: _Minimizer, pq: np.ndarray, tq: np.ndarray,
                   zeta_parity: tuple[int, int], kappa: float, rtol: float, sector_check: bool, max_iter: int,
                   seconds_left: Callable[[], float]) -> _Solved:
    """Minimize on the mirror-symmetric quarter, expand, check the full space; continue on the full sheet
    where the symmetric state is unstable there."""
    pts, tri = mirror_quarter(pq, tq)
    src, fx, fy = mirror_quarter_sources(pq)
    reduced = build_quarter_problem(pq, tq, scene, zeta_parity)
    problem = build_tension_field_problem(pts, tri, scene)
    res, U_plane, planar = minimizer.first_phase(reduced, (pq, tq), symmetric=True)
    phases = [res]
    q = problem.unknowns(expand_quarter(reduced.displacement(res.q), src, fx, fy, zeta_parity))
    sectors = sector_bases(problem, src, fx, fy, zeta_parity) if sector_check else None
    check = full_space_check(problem, q, kappa, scene.seed, sectors=sectors)
    converged = bool(res.converged and check["stable"] and check["residual"] <= rtol)
    if res.converged and not check["stable"]:
        # NOTE: a symmetric critical point that is unstable to a non-symmetric mode: the symmetric
        # answer is not a local minimum of the full problem, so continue there (honest, slow).
        left = seconds_left()
        res2 = minimizer.minimize(problem, q, max(max_iter - res.iterations, 1), max(left, 1.0))
        phases.append(res2)
        q = res2.q
        converged = bool(res2.converged)
    return _Solved(problem, q, U_plane, planar, phases, check, converged, reduced.n_unknowns)


def _report(scene: Scene, solved: _Solved, *, symmetry: str, zeta_parity: tuple[int, int],
            coarse: Solution | None, t_coarse: float, n_budget: int, rtol: float, nc_rtol: float, h: float,
            amplitude: float) -> dict[str, Any]:
    """converged, iterations, message and ``meta.extra`` of the minimization (for :func:`_solution`)."""
    phases, check, problem = solved.phases, solved.check, solved.problem
    last = phases[-1]
    history = [hh for ph in phases for hh in ph.history]
    timings: dict[str, float] = {}
    for ph in phases:
        for k, v in ph.timings.items():
            timings[k] = timings.get(k, 0.0) + v
    if check is not None:
        timings["full_space_check"] = check["wall"]
    extra = {
        "domain": "full",
        "symmetry": symmetry,
        "zeta_parity": tuple(zeta_parity) if symmetry == "quarter" else None,
        "n_dofs_solved": int(solved.n_dofs_solved),
        # λ_min over all full-sheet unknowns at the expanded symmetric state (quarter mode), and whether
        # the full-sheet continuation was needed because it was < −κ
        "full_space_check": check,
        "full_continuation": len(phases) > 1,
        "start": "continuation" if coarse is not None else "random",
        "start_from": coarse.resolution.key() if coarse is not None else None,
        "start_wall": t_coarse,
        "n_triangles_mesh": int(problem.ref.n_triangles),
        "n_triangles_budget": int(n_budget),
        "criterion": "||grad U||_2 <= rtol * 2 T W and lambda_min(K, M) >= -nc_rtol T / h^2",
        "rtol": rtol,
        "nc_tol": nc_rtol * scene.T / h**2,
        # the last λ_min: full-space check (quarter mode without continuation; NaN where its inertia
        # proved every eigenvalue > −κ without computing one) or the minimizer's own
        "lambda_min": check["lambda_min"] if check is not None and len(phases) == 1 else last.lambda_min,
        "lambda_min_solved_space": last.lambda_min,
        "n_negative_curvature_steps": int(sum(ph.n_nc_steps for ph in phases)),
        "stress_measure": "second Piola-Kirchhoff S = C:E (per flat facet)",
        "energy_history": [hh["energy"] for hh in history],
        "step_kinds": [hh["kind"] for hh in history],
        "timings": timings,
        "U_plane": solved.U_plane,
        "planar_converged": bool(solved.planar.meta.converged),
        "perturbation_amplitude": amplitude,
    }
    message = (last.message if check is None or len(phases) > 1 or check["stable"]
               else last.message + f"; full-space check: λ_min = {check['lambda_min']:.3e} "
               f"(K + κM not positive definite: an eigenvalue ≤ −κ = {-extra['nc_tol']:.3e})")
    return {"converged": solved.converged, "iterations": int(sum(ph.iterations for ph in phases)),
            "message": message, "extra": extra}


def _solution(scene: Scene, resolution: Resolution, problem: TensionFieldProblem, q: np.ndarray,
              U_plane: float, report: dict[str, Any], amplitude: float, h: float, t_start: float) -> Solution:
    """The Solution of the full-sheet state q: fields, Φ² and Δ̃ (:mod:`.confinement`), and its SolveMeta.

    ``report``: converged, iterations, message and extra of the minimization; the full-sheet residual,
    the wall time, the post-processing time and the ``folded`` flag are added here.
    """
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

    midline, (xs, phi2_x), confinement = midline_measurements(ref, u, scene.L, scene.nu, scene.T)
    area_w = ref.area / ref.area.sum()
    energy_full = problem.enthalpy(q)  # the full-sheet enthalpy of the reported (expanded) state
    residual_full = float(np.linalg.norm(problem.gradient(q))) / (2.0 * scene.T)
    realized = problem.reaction_tension(q)
    extra: dict[str, Any] = dict(report["extra"])
    extra["timings"] = {**extra["timings"], "post": time.perf_counter() - t}
    # NOTE: on a mesh too coarse to resolve folds with k_y/k_x > (σ_xx/|σ_yy|)^½ the planar state is
    # a genuine local minimum of the discrete energy and the solve returns it (folded = False).
    extra["folded"] = bool(np.abs(u[:, 2]).max() > 10.0 * max(amplitude, 1e-3) * h)
    meta = SolveMeta(solver="dmesh", converged=report["converged"], iterations=report["iterations"],
                     residual=residual_full, n_dofs=int(problem.n_unknowns),
                     wall_time=time.perf_counter() - t_start, message=report["message"], extra=extra)
    return Solution(
        scene=scene,
        resolution=resolution,
        meta=meta,
        points=ref.points.copy(),
        triangles=ref.triangles.copy(),
        sample_stress=sample_stress,
        sample_displacement=sample_displacement,
        energy=float(energy_full),
        realized_tension=realized,
        reference_planar_energy=float(U_plane),
        confinement=confinement,
        diagnostics={
            **midline,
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
