"""The fem wrinkled state's solve (:func:`solve_wrinkled`): the mesh, the symmetry classes, the Solution.

The model, the symmetry classes, the starts and the certificate are described in
:mod:`solvers.fem.wrinkled`; this module holds the solve's mesh (:func:`wrinkle_nodes`), its mesh sequence
(:func:`sequence_levels`), its cost bound (``TIME_BUDGET``) and the Solution of the lowest branch
(:func:`finish_wrinkled`).
"""

from __future__ import annotations

import math
import time
from typing import Any

import numpy as np

from solvers.api import (MinimumCertificate, NotSupported, Resolution, Scene, Solution, SolveMeta,
                         budget_clock)
from solvers.fem.linalg import SPDSolver
from solvers.fem.mesh import plate_nodes, tensor_triangles
from solvers.fem.plate import HermiteSpace1D
from solvers.fem.wrinkled.certificate import classify_branches
from solvers.fem.wrinkled.class_solve import ClassSolve, solve_class
# FINE_TIERS: the tiers whose solves are computed once and archived (they also go along the ε chain)
from solvers.fem.wrinkled.eps_chain import TIERS as FINE_TIERS
from solvers.fem.wrinkled.eps_chain import solve_class_fine, uses_chain
from solvers.fem.wrinkled.field import WrinkledField

__all__ = ["Y_PARITIES", "WRINKLE_Y_SHARE", "ROWS_NEEDED", "SEQUENCE_BASE_LEVEL", "SEQUENCE_MAX_STEPS",
           "TIME_BUDGET", "FINE_TIER_BUDGET", "time_budget", "wrinkle_nodes", "sequence_levels",
           "solve_wrinkled", "best_branch", "finish_wrinkled", "solve"]

#: y-parities of ζ solved (ζ even in x throughout; see module docstring).
Y_PARITIES = (1, -1)
#: ny² ≈ WRINKLE_Y_SHARE · N_rect: more rows across the width than the buckling mesh (0.8), because the
#: wrinkles are finer than the threshold mode and vary slowly along x in the bulk.
WRINKLE_Y_SHARE = 2.0
#: Rows per wavelength this discretization needs for 1 % on λ, A and U, in the harness's convention
#: (``repro/observables/wrinkled.py``): rows per *full period* 2|y⁺ − y⁻|/h, the paper's λ = |y⁺ − y⁻|
#: being the half period.  Measured (benchmarks/RESULTS_wrinkled_fem.md, section 2): one branch
#: (y-even, from sine8, t/W = 4e-5) followed across ci −1, 0, +1 by mesh sequencing; at 10.7 rows per
#: period (5.4 per |y⁺ − y⁻|, ci 0) it differs from the 21.6-row solution (ci +1) by 0.52 % in λ,
#: 0.35 % in A, 2.3e-6 in U and 0.66 % in U_plane − U; with an order ≥ 2 the error of the finer solution
#: is ≤ 1/3 of that difference, so the error at 10.7 rows is < 0.9 % (< 1 %).  At 6.1 rows (ci −1) the
#: branch is not even the same (13 against 11 half-waves; λ off by 14 %).
ROWS_NEEDED = 10.8
#: Mesh sequencing: each solve starts on this level of its tier (at most SEQUENCE_MAX_STEPS below the
#: requested one) and refines level by level (``sequence_levels``).
#: NOTE: off by default (0 steps).  Measured at t/W = 4e-5 on ci −1 (benchmarks/RESULTS_wrinkled_fem.md):
#: started from ci −2, whose rows cannot resolve the wrinkles (it buckles at the grid scale, λ = h), the
#: finer level needed 145 and 67 Newton iterations (after 77 and 76 on ci −2), against 96 and 107 for
#: the direct solve; prolonging a converged coarse state lands in a strongly indefinite region.  Mesh
#: sequencing is used to follow one branch across meshes (``trace``) in the convergence study.
#: Ladders sized from the wavelength instead (5–8 rows per period on the coarse level, ``nested``,
#: issue 19) did not make the fine level a polish either: 48–105 steps there (RESULTS §11).
SEQUENCE_BASE_LEVEL = -2
SEQUENCE_MAX_STEPS = 0
#: Cost bound of one solve (CPU s of the solving thread, ``solvers.api.budget_clock``; all classes); a
#: solve that runs out returns converged = False.  ``FINE_TIER_BUDGET`` on the standard and paper tiers,
#: whose solves are computed once and archived (issue 20): the ε chain of the benchmark scene on
#: standard −1 is ≈ 340 CPU s per class (RESULTS_wrinkled_fem.md §13), beyond the ci bound for two.
#: NOTE: 12 h there, because a stored row is final for its code version: a solve cut by the budget is
#: archived as not converged, while one stopped with the run (SIGTERM at a sitting's end) stores nothing
#: and resumes its ε chain from the kept minima (``eps_chain``, "Across processes").  The archived rows at
#: standard −1 took up to 2488 CPU s under load with the 200-step cap; a level-0 chain (4× the unknowns,
#: up to 600 steps per point) is hours.  The bound is for a runaway solve only.
TIME_BUDGET = 600.0
FINE_TIER_BUDGET = 12 * 3600.0


def time_budget(resolution: Resolution) -> float:
    """The cost bound of a solve on ``resolution``: ``TIME_BUDGET``, or on the fine tiers the larger of it
    and ``FINE_TIER_BUDGET``."""
    return TIME_BUDGET if resolution.tier not in FINE_TIERS else max(TIME_BUDGET, FINE_TIER_BUDGET)


def wrinkle_nodes(L: float, resolution: Resolution) -> tuple[np.ndarray, np.ndarray]:
    """Mesh lines of the wrinkled state: the triangle budget / 2 rectangles (``mesh.plate_nodes``)."""
    return plate_nodes(L, resolution, "graded", y_share=WRINKLE_Y_SHARE)



def sequence_levels(resolution: Resolution) -> list[Resolution]:
    """Mesh sequence of a solve: from ``SEQUENCE_BASE_LEVEL`` of the tier (or the requested level, if
    coarser) up to the requested level, each level started from the solution of the previous one."""
    base = min(resolution.level, max(SEQUENCE_BASE_LEVEL, resolution.level - SEQUENCE_MAX_STEPS))
    return [Resolution(resolution.tier, lev) for lev in range(base, resolution.level + 1)]


def solve_wrinkled(
    scene: Scene,
    resolution: Resolution,
    *,
    scaling: str = "jacobi",
    scale_perturbation_seed: int | None = None,
    parities: tuple[int, ...] = Y_PARITIES,
) -> Solution:
    """The wrinkled state of ``scene`` (see module docstring); ``scaling`` and the perturbation seed
    exist for the invariance test, ``parities`` to restrict the classes solved.  On the fine tiers a
    small ε is reached along the ε chain on the level's companion mesh, then polished on the level's own
    (``wrinkled.eps_chain.solve_class_fine``)."""
    if scene.clamp != "clamped":
        raise NotSupported("fem wrinkled: only clamped short edges (u_y = 0) are implemented")
    t0 = time.perf_counter()
    deadline = budget_clock() + time_budget(resolution)  # CPU s of this thread (api.budget_clock)
    meshes = [wrinkle_nodes(scene.L, r) for r in sequence_levels(resolution)]
    x, y = meshes[-1]
    solver = SPDSolver()
    if uses_chain(scene, resolution) and len(meshes) == 1 and scale_perturbation_seed is None:
        solves = [solve_class_fine(scene, resolution, lambda r: wrinkle_nodes(scene.L, r), py,
                                   scaling=scaling, deadline=deadline, solver=solver) for py in parities]
    else:
        solves = [solve_class(scene, meshes, py, scaling=scaling,
                              scale_perturbation_seed=scale_perturbation_seed, deadline=deadline,
                              solver=solver) for py in parities]
    return finish_wrinkled(scene, resolution, (x, y), solves, scaling=scaling, t0=t0, deadline=deadline)


def best_branch(solves: list[ClassSolve], certs: list[tuple[MinimumCertificate, dict[str, float]]]) -> int:
    """Index of the lowest-energy certified branch, else of the lowest-energy one."""
    return sorted(range(len(solves)), key=lambda i: (not certs[i][0].certified, solves[i].energy))[0]


def finish_wrinkled(scene: Scene, resolution: Resolution, mesh: tuple[np.ndarray, np.ndarray],
                    solves: list[ClassSolve], *, scaling: str, t0: float, deadline: float | None,
                    extra: dict[str, Any] | None = None, diagnostics_extra: dict[str, float] | None = None,
                    ) -> Solution:
    """The Solution of the class solves on ``mesh`` (``classify_branches``, then the lowest branch)."""
    x, y = mesh
    solves, certs, branches = classify_branches(scene, mesh, solves, scaling=scaling, deadline=deadline)
    # the lowest-energy certified branch, else the lowest-energy one
    best = best_branch(solves, certs)
    cs, (cert, info) = solves[best], certs[best]
    wfield = WrinkledField(x, y, cs.raw, scene.nu)
    p, t = tensor_triangles(x, y, np.ones((x.size - 1, y.size - 1), dtype=bool))
    res = cs.result
    messages = [f"{b.label}: U = {b.energy:.12g}, {'certified' if c.certified else 'NOT certified'} "
                f"(n_neg = {c.n_negative}, decrement {s.result.decrement:.1e}; {s.result.message})"
                for b, (c, _), s in zip(branches, certs, solves)]
    diagnostics: dict[str, float] = {
        "eps_c_mesh": float(np.nanmax([s.eps_c for s in solves])) if any(np.isfinite(s.eps_c) for s in solves)
        else math.nan,
        "condition_scaled_hessian": cs.condition,
        "newton_decrement": res.decrement,
        "newton_iterations": float(res.iterations),
        "parity_y": float(cs.parity_y),
        "nx": float(x.size - 1),
        "ny": float(y.size - 1),
        **info,
        **(diagnostics_extra or {}),
    }
    for s_ in solves:
        tag = {1: "even", -1: "odd", 0: "free"}[s_.parity_y]
        diagnostics.update({f"{k}_y_{tag}": v for k, v in s_.info.items()})
        diagnostics[f"energy_y_{tag}"] = s_.energy
        diagnostics[f"iterations_y_{tag}"] = float(s_.result.iterations)
        diagnostics[f"wall_time_y_{tag}"] = s_.wall_time
    rt = scene.T
    if cs.problem.has_grip:
        g = cs.problem.gradient(res.q)
        rt = float(scene.T + 0.5 * g[cs.problem.grip_index])  # ∂E/∂a / (2W): the variational reaction
    else:
        yq, wq = HermiteSpace1D(y).quadrature()
        rt = float(wq @ wfield.stress(np.full_like(yq, scene.L / 2), yq)[0])
    meta = SolveMeta(
        solver="fem",
        converged=bool(cert.certified),
        iterations=int(sum(s_.result.iterations for s_ in solves)),
        residual=float(cert.gradient_norm),
        n_dofs=int(sum(s_.problem.n for s_ in solves)),
        wall_time=time.perf_counter() - t0,
        message="; ".join(messages),
        extra={"element": "BFS (bicubic Hermite) for u_x, u_y, ζ; tensor mesh", "nx": x.size - 1,
               "ny": y.size - 1, "scaling": scaling, **(extra or {})},
    )
    return Solution(
        scene=scene,
        resolution=resolution,
        meta=meta,
        points=p.T.copy(),
        triangles=t.T.copy(),
        sample_stress=wfield.stress,
        sample_displacement=wfield.displacement,
        energy=float(cs.energy),
        realized_tension=rt,
        reference_planar_energy=float(cs.planar_energy),
        certificate=cert,
        branches=tuple(branches),
        h_across=float(np.diff(y)[y.size // 2]),
        rows_needed=ROWS_NEEDED,
        diagnostics={k: float(v) for k, v in diagnostics.items()},
    )


def solve(scene: Scene, resolution: Resolution) -> Solution:
    """The ``wrinkled`` state (``state="wrinkled"``, ε > 0)."""
    return solve_wrinkled(scene, resolution)
