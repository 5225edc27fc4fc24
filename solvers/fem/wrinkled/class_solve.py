"""One symmetry class of the fem wrinkled state minimized from one start (:func:`solve_class`).

The class is ζ even in x and of parity ``parity_y`` in y (:mod:`solvers.fem.wrinkled`, "Symmetry and
branches"); the start is built by :mod:`solvers.fem.wrinkled.starts`, the Newton solve is
:func:`solvers.fem.newton.minimize` in scaled unknowns p = q / s (``SCALINGS``, :func:`_scale`; see
:mod:`solvers.fem.wrinkled`, "Unknown scaling").  The record of one solve is :class:`ClassSolve`.
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np

from solvers.api import Scene
from solvers.fem.fvk import FvKProblem, state_parities
from solvers.fem.linalg import SPDSolver, condition_estimate
from solvers.fem.newton import MAX_ITERATIONS, MinimizeResult, minimize
from solvers.fem.wrinkled.field import prolong
from solvers.fem.wrinkled.starts import planar_state, relaxed_start, seed_zeta, threshold_mode

__all__ = ["SCALINGS", "IN_PLANE_RELAXATION", "energy_scale", "ClassSolve", "in_plane_relaxation",
           "solve_class"]

SCALINGS = ("jacobi", "none")
#: Nonlinear elimination of the in-plane field in the Newton iteration (``in_plane_relaxation``).
#: NOTE: off.  Measured at t/W = 4e-5, ci −1, start "default": 200 (not converged) and 192 Newton
#: iterations with it, 96 and 107 without; the shifted steps are made for the coupled system.
IN_PLANE_RELAXATION = False


def energy_scale(scene: Scene) -> float:
    """T̃² L̃: the planar enthalpy's magnitude (−½ T̃² L̃ for a uniform strip), the unit of convergence."""
    return scene.T**2 * scene.L



@dataclass
class ClassSolve:
    """One symmetry class solved from one start: the Newton record and what it gives."""

    parity_y: int
    label: str
    problem: FvKProblem
    result: MinimizeResult
    raw: dict[str, np.ndarray]
    energy: float
    planar_energy: float
    eps_c: float = math.nan
    condition: float = math.nan
    wall_time: float = 0.0
    info: dict[str, float] = field(default_factory=dict)


def _scale(problem: FvKProblem, scaling: str, perturbation_seed: int | None) -> np.ndarray:
    if scaling == "jacobi":
        s = 1.0 / np.sqrt(problem.reference_diagonal())
    elif scaling == "none":
        s = np.ones(problem.n)
    else:
        raise ValueError(f"scaling must be one of {SCALINGS}, got {scaling!r}")
    if perturbation_seed is not None:  # for the invariance test: random factors in [0.1, 10]
        s = s * 10.0 ** np.random.default_rng(perturbation_seed).uniform(-1.0, 1.0, s.size)
    return s




def in_plane_relaxation(problem: FvKProblem, solver: SPDSolver) -> Callable[[np.ndarray], np.ndarray]:
    """q ↦ q with the in-plane part replaced by its exact minimizer at fixed ζ.

    The FvK enthalpy is quadratic in u at fixed ζ with the constant linear elastic stiffness K_uu, so
    u ← u − K_uu⁻¹ ∇_u U(u, ζ) is exact; K_uu is factorized once.
    """
    su = slice(0, problem.slices["zeta"].start)
    solve_uu = SPDSolver(solver.method).factor(problem.hessian(np.zeros(problem.n))[su, su])
    if solve_uu is None:
        raise RuntimeError("in-plane stiffness not positive definite")

    def relax(q: np.ndarray) -> np.ndarray:
        out = q.copy()
        out[su] -= solve_uu(problem.gradient(q)[su])
        return out

    return relax


def condition_and_release(res: MinimizeResult) -> tuple[float, MinimizeResult]:
    """(κ₁ of the scaled Hessian at the result, the result without its factor and matrix).

    NOTE: measured (issue 22): a kept result's Cholesky factor and scaled Hessian are the largest arrays
    of a wrinkled solve, and a ClassSolve keeps its result through the certificate and the escape; the
    certificate needs only to know that the factor at q existed, which ``converged`` says (``minimize``
    converges only at μ = 0 with a factor).  Releasing them cut the peak of fem ci 0 at L̃ = 16
    (RESULTS_wrinkled_fem.md §13)."""
    cond = math.nan
    if res.factor is not None and res.scaled_hessian is not None:
        cond = condition_estimate(res.scaled_hessian, res.factor)
    return cond, dataclasses.replace(res, factor=None, scaled_hessian=None)


def solve_class(
    scene: Scene,
    meshes: list[tuple[np.ndarray, np.ndarray]],
    parity_y: int,
    *,
    scaling: str = "jacobi",
    scale_perturbation_seed: int | None = None,
    deadline: float | None = None,
    solver: SPDSolver | None = None,
    trace: list[dict[str, Any]] | None = None,
    start_raw: dict[str, np.ndarray] | None = None,
    max_iterations: int = MAX_ITERATIONS,
) -> ClassSolve:
    """Minimize the FvK enthalpy in the class (ζ even in x, parity ``parity_y`` in y) from scene.start,
    on the mesh sequence ``meshes`` (coarse to fine; the start is built on the first).  ``trace``, if
    given, receives one record per mesh (nodes, raw fields, U, U_plane, Newton result): a branch
    followed across meshes, for convergence studies.  ``start_raw``: start instead from these raw fields
    on the first mesh (another ε's minimum of this class: ``wrinkled.eps_chain``); ``max_iterations``:
    the Newton steps allowed on each mesh."""
    t0 = time.perf_counter()
    solver = solver or SPDSolver()
    parity = "even" if parity_y == 1 else "odd"
    raw: dict[str, np.ndarray] | None = None
    info: dict[str, float] = {}
    for m, (x_nodes, y_nodes) in enumerate(meshes):
        problem = FvKProblem(x_nodes, y_nodes, nu=scene.nu, T=scene.T, B=scene.bending_modulus,
                             loading=scene.loading, parities=state_parities(1, parity_y))
        level_solver = SPDSolver(solver.method)
        q_plane = planar_state(problem, level_solver)
        U_plane = problem.enthalpy(q_plane)
        eps_c = math.nan
        if m == 0 and start_raw is not None:
            q0, label = problem.from_raw(start_raw), "continued from another ε"
        elif raw is None:
            mode = None
            if scene.start in ("default", "threshold"):
                eps_c, mode = threshold_mode(problem, q_plane)
            cz, label = seed_zeta(problem, scene.start, parity_y, scene.seed, mode)
            q0 = relaxed_start(problem, q_plane, cz, level_solver)
        else:
            q0 = problem.from_raw(prolong(raw, meshes[m - 1], (x_nodes, y_nodes)))
        s = _scale(problem, scaling, scale_perturbation_seed)
        relax = in_plane_relaxation(problem, level_solver) if IN_PLANE_RELAXATION else None
        res = minimize(problem, q0, s, energy_scale=energy_scale(scene), deadline=deadline,
                       solver=level_solver, relax=relax, max_iterations=max_iterations)
        info[f"iterations_mesh_{m}"] = float(res.iterations)
        raw = problem.raw(res.q)
        if trace is not None:
            trace.append({"x": x_nodes, "y": y_nodes, "raw": raw, "energy": res.energy,
                          "planar_energy": U_plane, "result": res})
        if m == 0:
            eps_c0 = eps_c
        if not res.converged and m < len(meshes) - 1 and "time budget" in res.message:
            break
    cond, res = condition_and_release(res)
    return ClassSolve(parity_y=parity_y, label=f"{label}, ζ y-{parity}", problem=problem, result=res,
                      raw=raw, energy=res.energy, planar_energy=U_plane, eps_c=eps_c0,
                      condition=cond, wall_time=time.perf_counter() - t0, info=info)
