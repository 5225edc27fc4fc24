"""Semismooth Newton and smoothed-density continuation of the fem solver, for a convex C¹ enthalpy (the
tension-field state; ``solvers.fem.tension_field``).  The shifted Newton of the non-convex wrinkled state
is ``solvers.fem.newton.minimize``: two methods, not one — their line searches (a root of φ′ here, Armijo on
U there), steps and convergence tests differ, and each is kept as it was measured.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from solvers.api import budget_clock
from solvers.fem.linalg import SPDSolver

__all__ = [
    "SEMISMOOTH_RTOL",
    "ETA_SCHEDULE",
    "SemismoothResult",
    "convex_line_search",
    "semismooth_newton",
    "ContinuationResult",
    "continuation",
]

# ------------------------------------------------------------------------------------------------
# Semismooth Newton and smoothed-density continuation for a convex C¹ enthalpy (tension field)
# ------------------------------------------------------------------------------------------------
# The problem is any object with ``gradient``, ``enthalpy``, ``hessian(q, regularization, blend)`` and
# ``with_material`` (``relaxed_problem.RelaxedProblem``).  Convergence: ‖∇U‖₂ ≤ rtol · force_scale,
# force_scale a reference nodal force (the planar clamp reactions in the tension-field state).  Each
# step uses ``convex_line_search`` and the shared SPD solver (CHOLMOD when scikit-sparse is installed,
# reusing its symbolic analysis).  The Newton matrix is regularized by δ·D_Hooke at the wrinkled/slack
# quadrature points; that changes only the search direction, never the energy or the residual.

#: ``semismooth_newton`` defaults: tolerance on ‖∇U‖₂ / force_scale, iteration bound, δ.
SEMISMOOTH_RTOL = 1e-10
SEMISMOOTH_MAX_ITERATIONS = 100
SEMISMOOTH_REGULARIZATION = 1e-6
#: (residual/rtol threshold, κ): the blend band used while the residual exceeds threshold·rtol.
#: NOTE: empty by default: blending the tangent over the marginal band slowed Newton down on the ribbon
#: (the planar bulk is marginal, e₂ ≈ −ν e₁, so the band covers it and keeps it Hooke-stiff).
BLEND_SCHEDULE: tuple[tuple[float, float], ...] = ()
#: Continuation (default method): smoothing widths h = η·T̃ of ``relaxed.smoothed_energy``, one Newton
#: solve per η (warm started), then a semismooth polish on the exact density if its residual > rtol.
ETA_SCHEDULE: tuple[float, ...] = (1e-1, 1e-2, 1e-3, 1e-4, 1e-5, 1e-6)
#: Residual tolerance of the intermediate stages (the last stage and the exact check use ``rtol``).
STAGE_RTOL = 1e-8
#: Newton-matrix regularization of the continuation stages.  NOTE: δ = 1e-6 (the semismooth default)
#: stalls the smoothed solves on ci−1 at ~1e-5: the soft mode of the wrinkled zone has a curvature of
#: the order of 1e-6·Hooke, so the δ-term dominates it and the Newton step becomes too short.  The
#: smoothed tangent is positive definite in exact arithmetic; 1e-12 only guards the factorization.
CONTINUATION_REGULARIZATION = 1e-12
#: Iteration bounds: per continuation stage, and of the exact-density polish.
STAGE_MAX_ITERATIONS = 40
POLISH_ITERATIONS = 10


@dataclass
class SemismoothResult:
    """Outcome of ``semismooth_newton``: the iterate and an honest account of the iterations."""

    q: np.ndarray
    converged: bool
    iterations: int
    residual: float
    residual_history: list[float]
    enthalpy_history: list[float]
    step_history: list[float]
    message: str


def convex_line_search(
    problem: Any, q: np.ndarray, d: np.ndarray, g0: np.ndarray, max_evals: int = 30
) -> tuple[float, np.ndarray]:
    """Step α along d with |φ′(α)| ≤ ¼|φ′(0)| for the convex φ(α) = U(q + αd) (φ′ monotone).

    Tries α = 1; while φ′(α) < −¼|φ′(0)| the step is doubled (NOTE: this expansion matters: at the
    degenerate, non-quadratic minimum of the wrinkled zone plain Newton steps only converge linearly,
    with ratio ≈ 2/3 as for x⁴); then safeguarded regula falsi (Illinois) on φ′ within the bracket.
    Returns (α, ∇U(q + αd)).
    """
    dphi0 = float(g0 @ d)
    tol = 0.25 * abs(dphi0)
    lo, flo = 0.0, dphi0
    alpha = 1.0
    galpha = problem.gradient(q + alpha * d)
    fa = float(galpha @ d)
    n = 1
    while fa < -tol and n < max_evals // 2:
        lo, flo = alpha, fa
        alpha *= 2.0
        galpha = problem.gradient(q + alpha * d)
        fa = float(galpha @ d)
        n += 1
    if abs(fa) <= tol or fa < 0.0:
        return alpha, galpha
    hi, fhi = alpha, fa
    side = 0
    best = (abs(fa), alpha, galpha)
    while n < max_evals:
        alpha = (lo * fhi - hi * flo) / (fhi - flo)
        galpha = problem.gradient(q + alpha * d)
        fa = float(galpha @ d)
        n += 1
        if abs(fa) < best[0]:
            best = (abs(fa), alpha, galpha)
        if abs(fa) <= tol:
            break
        if fa < 0.0:
            lo, flo = alpha, fa
            if side == -1:  # Illinois modification: halve the stale end's value
                fhi *= 0.5
            side = -1
        else:
            hi, fhi = alpha, fa
            if side == 1:
                flo *= 0.5
            side = 1
    return best[1], best[2]


def semismooth_newton(
    problem: Any,
    q0: np.ndarray,
    *,
    force_scale: float,
    rtol: float = SEMISMOOTH_RTOL,
    max_iterations: int = SEMISMOOTH_MAX_ITERATIONS,
    regularization: float = SEMISMOOTH_REGULARIZATION,
    deadline: float | None = None,
    linear_solver: SPDSolver | None = None,
) -> SemismoothResult:
    """Semismooth Newton with line search for the convex C¹ enthalpy of ``problem``.

    Parameters
    ----------
    problem : relaxed_problem.RelaxedProblem
    q0 : ndarray, shape (n,)
        Initial guess.
    force_scale : float
        ‖R‖₂ of a reference nodal force vector; converged iff ‖∇U‖₂ ≤ rtol · force_scale.
    rtol, max_iterations, regularization : float, int, float
        Tolerance, iteration bound, and δ of the Newton-matrix regularization.
    deadline : float, optional
        ``solvers.api.budget_clock()`` value (this thread's CPU seconds) after which no new iteration is
        started (a cost bound: the
        result then says converged = False and why).
    linear_solver : SPDSolver, optional
        Reused between calls to keep CHOLMOD's symbolic analysis.
    """
    solver = linear_solver or SPDSolver()
    q = q0.copy()
    g = problem.gradient(q)
    res_hist = [float(np.linalg.norm(g)) / force_scale]
    U_hist = [problem.enthalpy(q)]
    steps: list[float] = []
    converged = res_hist[-1] <= rtol
    it = 0
    message = "converged" if converged else ""
    while not converged and it < max_iterations:
        if deadline is not None and budget_clock() > deadline:
            message = (f"time budget exhausted after {it} iterations "
                       f"(residual {res_hist[-1]:.1e} > {rtol:.0e})")
            break
        # blending band κ of the tangent (relaxed.tangent): wide while far from the solution, then
        # shrunk; κ = 0 (the exact generalized Hessian) once the residual is below 1e3·rtol.
        r = res_hist[-1]
        kappa = next((k for thr, k in BLEND_SCHEDULE if r > thr * rtol), 0.0)
        K = problem.hessian(q, regularization, kappa)
        try:
            d = -solver.solve(K, g)
        except RuntimeError as exc:  # singular factor
            message = f"linear solve failed: {exc}"
            break
        if not np.all(np.isfinite(d)) or float(g @ d) >= 0.0:
            message = "Newton direction is not a descent direction"
            break
        alpha, g = convex_line_search(problem, q, d, g)
        q = q + alpha * d
        it += 1
        steps.append(alpha)
        res_hist.append(float(np.linalg.norm(g)) / force_scale)
        U_hist.append(problem.enthalpy(q))
        converged = res_hist[-1] <= rtol
    if converged:
        message = message or "converged"
    elif not message:
        message = f"not converged after {it} iterations"
    return SemismoothResult(q, converged, it, res_hist[-1], res_hist, U_hist, steps, message)


@dataclass
class ContinuationResult(SemismoothResult):
    """Outcome of ``continuation``: the final iterate, judged on the *exact* relaxed enthalpy.

    ``residual`` is ‖Pᵀ∇U_exact‖₂ / force_scale at ``q``; ``stages`` has one record per stage
    (η, h, iterations, final smoothed residual, exact residual, exact enthalpy, message); the
    histories concatenate those of the stages (residual and enthalpy of the energy being minimized).
    """

    stages: list[dict[str, Any]] = field(default_factory=list)


def continuation(
    problem: Any,
    q0: np.ndarray,
    *,
    force_scale: float,
    strain_scale: float,
    rtol: float = SEMISMOOTH_RTOL,
    etas: tuple[float, ...] = ETA_SCHEDULE,
    stage_rtol: float = STAGE_RTOL,
    stage_max_iterations: int = STAGE_MAX_ITERATIONS,
    polish_iterations: int = POLISH_ITERATIONS,
    regularization: float = CONTINUATION_REGULARIZATION,
    deadline: float | None = None,
) -> ContinuationResult:
    """Minimize the exact relaxed enthalpy by continuation on the smoothed density, then polish.

    For η in ``etas`` (decreasing) Newton minimizes U_h, the enthalpy with the C^∞ density
    ``relaxed.smoothed_energy`` of width h = η·``strain_scale``, warm started from the previous stage,
    to ‖∇U_h‖ ≤ ``stage_rtol``·force_scale (``rtol`` on the last stage).  U_h is convex with a
    Lipschitz Hessian, so Newton converges quadratically once near its minimizer; U_h decreases
    monotonically to U as h ↓ 0 (φ_h ≥ φ_h′ ≥ (t)₊² for h ≥ h′), and the minimizer moves by O(h).
    Convergence is then judged on the exact relaxed enthalpy: if ‖Pᵀ∇U‖ > rtol·force_scale, at most
    ``polish_iterations`` semismooth Newton steps on the exact density follow, and the iterate of lowest
    exact residual is returned.

    Parameters
    ----------
    problem : relaxed_problem.RelaxedProblem
        The exact problem (``smoothing`` = 0).
    q0 : ndarray, shape (n,)
        Initial guess (the planar solution in ``solve_tension_field``).
    force_scale, strain_scale : float
        ‖R‖₂ of the reference forces (as in ``semismooth_newton``), and the strain scale e_ref (T̃ for
        the ribbon).
    rtol, etas, stage_rtol, stage_max_iterations, polish_iterations, regularization, deadline
        Tolerances, schedule and bounds (module constants); δ of the Newton matrix; wall-time bound.

    References
    ----------
    Smoothing-plus-continuation for nonsmooth convex minimization: Chen & Mangasarian, Comput. Optim.
    Appl. 5, 97 (1996) (the softplus "neural network" smoothing of the plus function).
    """
    solver = SPDSolver()
    q = q0.copy()
    res_hist: list[float] = []
    U_hist: list[float] = []
    steps: list[float] = []
    stages: list[dict[str, Any]] = []
    its = 0
    message = ""
    for k, eta in enumerate(etas):
        h = eta * strain_scale
        pb = problem.with_material(problem.material, h)
        last = k == len(etas) - 1
        r = semismooth_newton(pb, q, force_scale=force_scale, rtol=rtol if last else stage_rtol,
                              max_iterations=stage_max_iterations, regularization=regularization,
                              deadline=deadline, linear_solver=solver)
        q = r.q
        its += r.iterations
        res_hist += r.residual_history
        U_hist += r.enthalpy_history
        steps += r.step_history
        g_exact = float(np.linalg.norm(problem.gradient(q))) / force_scale
        stages.append({"eta": eta, "h": h, "iterations": r.iterations, "residual_smoothed": r.residual,
                       "residual_exact": g_exact, "enthalpy_exact": problem.enthalpy(q),
                       "message": r.message})
        if "time budget" in r.message:
            message = f"stage η = {eta:.0e}: {r.message}"
            break
    residual = float(np.linalg.norm(problem.gradient(q))) / force_scale
    if residual > rtol and not message and polish_iterations > 0:
        r = semismooth_newton(problem, q, force_scale=force_scale, rtol=rtol,
                              max_iterations=polish_iterations, regularization=regularization,
                              deadline=deadline, linear_solver=solver)
        its += r.iterations
        res_hist += r.residual_history
        U_hist += r.enthalpy_history
        steps += r.step_history
        stages.append({"eta": 0.0, "h": 0.0, "iterations": r.iterations, "residual_smoothed": r.residual,
                       "residual_exact": r.residual, "enthalpy_exact": r.enthalpy_history[-1],
                       "message": "exact-density polish: " + r.message})
        if r.residual < residual:
            q, residual = r.q, r.residual
    converged = residual <= rtol
    if converged:
        message = f"converged (exact-density residual {residual:.1e} ≤ {rtol:.0e} after η = {etas[-1]:.0e})"
    elif not message:
        message = f"not converged: exact-density residual {residual:.1e} > {rtol:.0e} after {its} iterations"
    return ContinuationResult(q, converged, its, residual, res_hist, U_hist, steps, message, stages)
