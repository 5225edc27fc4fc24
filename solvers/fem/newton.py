"""Newton's method for a smooth, non-convex energy: a local minimizer, in scaled unknowns.

For an energy U(q) with gradient g and sparse Hessian H (any object with ``enthalpy``, ``gradient`` and
``hessian``), the unknowns are scaled, q = s ⊙ p, so that the scaled Hessian Ĥ = S H S (S = diag s)
has a unit diagonal scale; each step solves

    (Ĥ + μ I) d = −ĝ,      ĝ = S g,

with the smallest shift μ ≥ 0 of the sequence 0, μ₀, 10 μ₀, … for which Ĥ + μ I is positive definite
(a Cholesky factor exists: ``linalg.SPDSolver.factor``) — a Levenberg–Marquardt-type modified Newton
(Nocedal & Wright, *Numerical Optimization*, 2nd ed., Sec. 3.4).  The step length is found by Armijo
backtracking on U, and after an accepted full step by expansion (α = 1.5, 2, 3, 4 while U decreases:
the wrinkled state's flat valleys are far from quadratic over one step); μ is lowered ×10 after a full
step (×100 after an expanded one) and raised ×10 after a short one (α < ¼).  Far from a minimum this
descends; near a non-degenerate minimum μ = 0 and the iteration is Newton's, quadratic.

Convergence (scaling-invariant): the Newton decrement δ² = gᵀ H⁻¹ g at μ = 0 (so H is positive definite
on the space solved in) satisfies δ² ≤ rtol² · energy_scale.  δ²/2 is the predicted energy drop to the
minimum, so this is a relative energy accuracy of rtol²; it does not depend on the scaling s (tested).
NOTE: below ``FULL_STEP_DECREMENT`` the full Newton step is taken without the energy comparison: there
the predicted drop is under the round-off of U itself.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any, Callable, Protocol

import numpy as np
import scipy.sparse as sp

from solvers.fem.linalg import Factor, SPDSolver

__all__ = ["Energy", "MinimizeResult", "minimize", "RTOL", "MAX_ITERATIONS"]

#: Relative Newton decrement δ/√energy_scale of convergence.
RTOL = 1e-9
MAX_ITERATIONS = 200
#: δ²/energy_scale below which the full step is taken without a line search (see module docstring).
FULL_STEP_DECREMENT = 1e-12
#: First nonzero shift (the scaled Hessian has a unit diagonal scale).
MU_FIRST = 1e-8
ARMIJO = 1e-4
#: Step lengths tried after an accepted full step (see the NOTE in ``minimize``).
EXPANSION = (1.5, 2.0, 3.0, 4.0)


class Energy(Protocol):
    def enthalpy(self, q: np.ndarray) -> float: ...
    def gradient(self, q: np.ndarray) -> np.ndarray: ...
    def hessian(self, q: np.ndarray) -> sp.spmatrix: ...


@dataclass
class MinimizeResult:
    """Outcome of ``minimize``: the iterate and an honest account of the iterations.

    ``decrement`` is the last relative Newton decrement δ/√energy_scale (computed at μ = 0; NaN if the
    Hessian was never positive definite), ``shift`` the last μ, ``factor`` the Cholesky factor of the
    scaled Hessian at ``q`` when it is positive definite (for condition estimates), ``history`` one
    record per iteration (U, δ, μ, α).
    """

    q: np.ndarray
    converged: bool
    iterations: int
    decrement: float
    shift: float
    message: str
    energy: float
    history: list[dict[str, float]] = field(default_factory=list)
    factor: Factor | None = None
    scaled_hessian: sp.csr_matrix | None = None


def minimize(
    problem: Energy,
    q0: np.ndarray,
    scale: np.ndarray,
    *,
    energy_scale: float,
    rtol: float = RTOL,
    max_iterations: int = MAX_ITERATIONS,
    deadline: float | None = None,
    solver: SPDSolver | None = None,
    relax: Callable[[np.ndarray], np.ndarray] | None = None,
) -> MinimizeResult:
    """Local minimizer of ``problem.enthalpy`` from q0 by shifted Newton in the unknowns p = q / scale.

    Parameters
    ----------
    problem : Energy
    q0 : ndarray (n,)
        Start.
    scale : ndarray (n,)
        Positive scale of each unknown (q = scale ⊙ p).
    energy_scale : float
        Energy unit of the convergence test (δ² ≤ rtol² · energy_scale).
    rtol, max_iterations : float, int
    deadline : float, optional
        ``time.perf_counter()`` after which no new iteration starts (reported as not converged).
    solver : SPDSolver, optional
        Reused to keep CHOLMOD's symbolic analysis.
    relax : callable q ↦ q, optional
        Exact minimization over a subset of the unknowns in which U is quadratic (for FvK: the in-plane
        field at fixed ζ), applied to the start, to every trial point of the line search and so to
        every iterate: the Newton step then acts on the reduced energy min_u U (nonlinear elimination).
    """
    solver = solver or SPDSolver()
    s = np.asarray(scale, float)
    S = sp.diags(s)
    q = np.array(q0, float)
    rx = relax if relax is not None else (lambda v: v)
    q = rx(q)
    U = problem.enthalpy(q)
    mu = 0.0
    history: list[dict[str, float]] = []
    message = ""
    decrement = math.nan
    for it in range(max_iterations + 1):
        g = problem.gradient(q)
        Hs = sp.csr_matrix(S @ problem.hessian(q) @ S)
        gs = s * g
        eye = sp.identity(q.size, format="csr")
        factor = None
        mu_try = mu
        while factor is None:
            factor = solver.factor(Hs + mu_try * eye if mu_try > 0 else Hs)
            if factor is None:
                mu_try = MU_FIRST if mu_try == 0.0 else 10.0 * mu_try
                if mu_try > 1e12:
                    break
        if factor is None:
            message = "no positive definite shift found"
            break
        mu = mu_try
        d = -factor(gs)
        dec2 = float(-(gs @ d))
        if mu == 0.0:
            decrement = math.sqrt(max(dec2, 0.0) / energy_scale)
            if decrement <= rtol:
                history.append({"U": U, "decrement": decrement, "mu": 0.0, "alpha": 0.0})
                return MinimizeResult(q, True, it, decrement, 0.0, "converged", U, history, factor, Hs)
        if it == max_iterations:
            message = f"not converged after {max_iterations} iterations (decrement {decrement:.1e})"
            break
        if deadline is not None and time.perf_counter() > deadline:
            message = f"time budget exhausted after {it} iterations (decrement {decrement:.1e})"
            break
        dq = s * d
        alpha = 1.0
        if mu == 0.0 and dec2 <= FULL_STEP_DECREMENT * energy_scale:
            q = rx(q + dq)
            U = problem.enthalpy(q)
        else:
            while True:
                q_new = rx(q + alpha * dq)
                U_new = problem.enthalpy(q_new)
                if U_new <= U - ARMIJO * alpha * dec2 or alpha < 1e-10:
                    break
                alpha *= 0.5
            if alpha < 1e-10:
                message = f"line search failed at iteration {it} (decrement {decrement:.1e}, μ = {mu:.1e})"
                break
            if alpha == 1.0:
                # NOTE: expansion.  In the flat valleys of the wrinkled state the energy is far from
                # quadratic over a Newton step (as x⁴, whose Newton step reaches only 1/3 of the way),
                # so longer steps along d are tried while they lower U.
                for trial in EXPANSION:
                    q_try = rx(q + trial * dq)
                    U_try = problem.enthalpy(q_try)
                    if U_try >= U_new:
                        break
                    alpha, U_new, q_new = trial, U_try, q_try
            q = q_new
            U = U_new
        history.append({"U": U, "decrement": decrement, "mu": mu, "alpha": alpha})
        if alpha >= 1.0:
            mu = 0.0 if mu <= MU_FIRST else mu / (10.0 if alpha == 1.0 else 100.0)
        elif alpha < 0.25:
            mu = max(MU_FIRST, 10.0 * mu)
    return MinimizeResult(q, False, len(history), decrement, mu, message, U, history)


def summary(result: MinimizeResult) -> dict[str, Any]:
    """Plain-number summary of a ``MinimizeResult`` (for diagnostics)."""
    return {"iterations": result.iterations, "decrement": result.decrement, "shift": result.shift,
            "converged": result.converged}
