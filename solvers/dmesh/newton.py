"""Damped Newton minimizer with a sparse Hessian and Armijo backtracking (JAX-MD style: pure functions in,
a small frozen state out).

Iteration (Nocedal & Wright, *Numerical Optimization*, Alg. 3.1 and §3.1 Armijo condition):

    H(q_k) p_k = −g(q_k),      q_{k+1} = q_k + α_k p_k,
    α_k = the first of 1, ½, ¼, … with  U(q_k + α p_k) ≤ U(q_k) + c₁ α g(q_k)·p_k   (c₁ = 10⁻⁴).

The linear systems may be solved inexactly by an iterative solver, to the relative accuracy
η_k = min(0.1, max(r_k, 0.1 rtol/r_k)), r_k = ‖g_k‖/force_scale: η_k = O(‖g_k‖) keeps Newton's quadratic
convergence (Dembo, Eisenstat & Steihaug, SIAM J. Numer. Anal. 19, 400 (1982)).

Convergence: ‖g(q_k)‖₂ ≤ rtol · force_scale, where ``force_scale`` is the magnitude of the applied load in
the same units as g (the caller supplies it; the planar solver uses the total clamp force in its mesh).  If
the Hessian is not positive definite along p (g·p ≥ 0) the step is replaced by steepest descent.

NOTE: close to the minimizer the Armijo decrease U(q_k) − U(q_{k+1}) ≈ ½ g·H⁻¹g can fall below the
round-off of U itself; then (and only then: predicted decrease < ``roundoff`` · |U|) a full Newton step
is accepted if it reduces ‖g‖, and the step is flagged in the history.  Every other accepted step
strictly decreases U.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Callable

import numpy as np
import scipy.sparse as sp

__all__ = [
    "NewtonState",
    "MinimizerResult",
    "backtrack",
    "newton_minimize",
    "LinearSolver",
    "SuperLUSolver",
    "CholmodSolver",
    "FrozenFactorPCG",
    "make_linear_solver",
    "LINEAR_SOLVERS",
]


class LinearSolver:
    """Solve H p = b for a symmetric positive definite sparse H; ``solve`` returns (p, info dict)."""

    name = "base"

    def solve(self, H: sp.spmatrix, b: np.ndarray, rtol: float | None = None) -> tuple[np.ndarray, dict]:
        """``rtol``: relative accuracy the caller needs (iterative solvers may stop there; direct ignore)."""
        raise NotImplementedError


class SuperLUSolver(LinearSolver):
    """scipy's SuperLU (``splu``) with a symmetric fill-reducing ordering.

    Default: ``permc_spec="MMD_AT_PLUS_A"`` with ``diag_pivot_thresh=0`` and SymmetricMode (SuperLU's
    setting for symmetric matrices); it was the fastest factorization of the planar Hessian at the
    paper's density, ahead of COLAMD and of CHOLMOD (benchmarks/RESULTS_planar_dmesh.md).
    """

    def __init__(self, permc_spec: str = "MMD_AT_PLUS_A") -> None:
        self.permc_spec = permc_spec
        self.name = f"superlu-{permc_spec}"

    def factor(self, H: sp.spmatrix) -> Callable[[np.ndarray], np.ndarray]:
        import scipy.sparse.linalg as spla

        A = sp.csc_matrix(H)
        if self.permc_spec == "COLAMD":
            lu = spla.splu(A, permc_spec="COLAMD")
        else:
            lu = spla.splu(
                A, permc_spec=self.permc_spec, diag_pivot_thresh=0.0, options={"SymmetricMode": True}
            )
        return lu.solve

    def solve(self, H: sp.spmatrix, b: np.ndarray, rtol: float | None = None) -> tuple[np.ndarray, dict]:
        return self.factor(H)(b), {"solver": self.name}


class CholmodSolver(LinearSolver):
    """CHOLMOD sparse Cholesky (scikit-sparse, optional dependency); the symbolic analysis is reused while
    the sparsity pattern stays the same."""

    name = "cholmod"

    def __init__(self, ordering: str = "default") -> None:
        from sksparse.cholmod import analyze  # optional dependency: imported where needed

        self._analyze = analyze
        self.ordering = ordering
        self.name = "cholmod" if ordering == "default" else f"cholmod-{ordering}"
        self._symbolic = None
        self._pattern: tuple[int, int] | None = None

    def factor(self, H: sp.spmatrix) -> Callable[[np.ndarray], np.ndarray]:
        A = sp.csc_matrix(H)
        key = (A.shape[0], A.nnz)
        if self._symbolic is None or self._pattern != key:
            self._symbolic = self._analyze(A, ordering_method=self.ordering)
            self._pattern = key
        f = self._symbolic.cholesky(A)
        return f

    def solve(self, H: sp.spmatrix, b: np.ndarray, rtol: float | None = None) -> tuple[np.ndarray, dict]:
        return self.factor(H)(b), {"solver": self.name}


class FrozenFactorPCG(LinearSolver):
    """Conjugate gradients preconditioned by the factorization of the *first* Hessian it sees.

    Newton's Hessians at a small strain T̃ differ from the first one by O(T̃), so CG preconditioned by
    that exact factor converges in a few iterations and the factorization (the dominant cost) is done
    once per solve instead of once per Newton step.  The CG tolerance is relative to ‖b‖ (``cg_rtol``);
    if CG does not reach it in ``cg_maxiter`` iterations the current Hessian is re-factored.
    """

    def __init__(self, direct: LinearSolver, cg_rtol: float = 1e-10, cg_maxiter: int = 40) -> None:
        self.direct = direct
        self.cg_rtol = cg_rtol
        self.cg_maxiter = cg_maxiter
        self.name = f"pcg[{direct.name}]"
        self._M: Callable[[np.ndarray], np.ndarray] | None = None

    def solve(self, H: sp.spmatrix, b: np.ndarray, rtol: float | None = None) -> tuple[np.ndarray, dict]:
        if self._M is None:
            self._M = self.direct.factor(H)  # type: ignore[attr-defined]
            return self._M(b), {"solver": self.name, "factored": True, "cg_iterations": 0}
        tol = self.cg_rtol if rtol is None else max(self.cg_rtol, rtol)
        x, its, ok = _pcg(H, b, self._M, tol, self.cg_maxiter)
        if not ok:
            self._M = self.direct.factor(H)  # type: ignore[attr-defined]
            return self._M(b), {"solver": self.name, "factored": True, "cg_iterations": its}
        return x, {"solver": self.name, "factored": False, "cg_iterations": its}


def _pcg(
    A: sp.spmatrix, b: np.ndarray, M: Callable[[np.ndarray], np.ndarray], rtol: float, maxiter: int
) -> tuple[np.ndarray, int, bool]:
    """Preconditioned conjugate gradients (Saad, *Iterative methods*, Alg. 9.1), x₀ = M b."""
    x = M(b)
    r = b - A @ x
    bn = float(np.linalg.norm(b))
    if bn == 0.0:
        return np.zeros_like(b), 0, True
    z = M(r)
    p = z.copy()
    rz = float(r @ z)
    for k in range(1, maxiter + 1):
        if np.linalg.norm(r) <= rtol * bn:
            return x, k - 1, True
        Ap = A @ p
        pAp = float(p @ Ap)
        if pAp <= 0.0:
            return x, k, False
        a = rz / pAp
        x += a * p
        r -= a * Ap
        z = M(r)
        rz_new = float(r @ z)
        p = z + (rz_new / rz) * p
        rz = rz_new
    return x, maxiter, bool(np.linalg.norm(r) <= rtol * bn)


#: Names accepted by :func:`make_linear_solver`.
LINEAR_SOLVERS = (
    "auto", "superlu", "superlu-colamd", "cholmod", "cholmod-metis",
    "pcg-superlu", "pcg-cholmod", "pcg-cholmod-metis",
)


def make_linear_solver(name: str = "auto") -> LinearSolver:
    """Linear solver by name (see ``LINEAR_SOLVERS``).

    "auto" = "pcg-superlu": frozen-factor PCG on scipy's SuperLU, the fastest by measurement
    (benchmarks/RESULTS_planar_dmesh.md); CHOLMOD (optional scikit-sparse) did not win, so it is
    available by name only.
    """
    if name == "auto":
        name = "pcg-superlu"
    if name == "superlu":
        return SuperLUSolver("MMD_AT_PLUS_A")
    if name == "superlu-colamd":
        return SuperLUSolver("COLAMD")
    if name == "cholmod":
        return CholmodSolver()
    if name == "cholmod-metis":
        return CholmodSolver("metis")
    if name == "pcg-superlu":
        return FrozenFactorPCG(SuperLUSolver("MMD_AT_PLUS_A"))
    if name == "pcg-cholmod":
        return FrozenFactorPCG(CholmodSolver())
    if name == "pcg-cholmod-metis":
        return FrozenFactorPCG(CholmodSolver("metis"))
    raise ValueError(f"linear solver must be one of {LINEAR_SOLVERS}, got {name!r}")


@dataclass(frozen=True)
class NewtonState:
    """Iterate of the Newton method.

    Attributes
    ----------
    q : ndarray, shape (n,)
        Unknowns.
    energy : float
        U(q).
    grad : ndarray, shape (n,)
        g(q) = ∇U(q).
    iteration : int
        Number of Newton steps taken to reach this state.
    """

    q: np.ndarray
    energy: float
    grad: np.ndarray
    iteration: int

    @property
    def grad_norm(self) -> float:
        return float(np.linalg.norm(self.grad))


@dataclass(frozen=True)
class MinimizerResult:
    """Outcome of a minimizer (:func:`newton_minimize`, and the negative-curvature Newton method of
    :func:`solvers.dmesh.nc_newton.nc_newton_minimize`): final state plus an honest report.

    Attributes
    ----------
    q : ndarray, shape (n,)
        Final unknowns.
    energy : float
        U(q).
    converged : bool
    iterations : int
        Steps taken (of every kind).
    residual : float
        ‖g‖₂ / force_scale at the final state.
    message : str
    history : tuple of dict
        One dict per step (energy, residual, step length α, and what the method records: linear-solve
        info and round-off acceptance for Newton; the step kind for the negative-curvature method).
    timings : dict
        Wall time (s) per phase.
    lambda_min : float
        Last computed λ_min(K, M) of a second-order check (NaN if never computed).
    n_nc_steps : int
        Negative-curvature steps taken.
    """

    q: np.ndarray
    energy: float
    converged: bool
    iterations: int
    residual: float
    message: str
    history: tuple[dict, ...] = field(default_factory=tuple)
    timings: dict[str, float] = field(default_factory=dict)
    lambda_min: float = float("nan")
    n_nc_steps: int = 0


def backtrack(
    energy: Callable[[np.ndarray], float],
    q: np.ndarray,
    p: np.ndarray,
    sufficient: Callable[[float, float], bool],
    max_backtracks: int,
    alpha: float = 1.0,
) -> tuple[float, float, bool]:
    """Backtracking line search: the first α of alpha, alpha/2, … with U(q + αp) finite and
    ``sufficient(α, U(q + αp))`` (e.g. Armijo's U(q + αp) ≤ U(q) + c₁ α g·p).

    Returns (α, U(q + αp), accepted); after ``max_backtracks`` failures, (the last α halved, the last U
    tried, False).
    """
    U_try = float("nan")
    for _ in range(max_backtracks):
        U_try = float(energy(q + alpha * p))
        if np.isfinite(U_try) and sufficient(alpha, U_try):
            return alpha, U_try, True
        alpha *= 0.5
    return alpha, U_try, False


def newton_minimize(
    energy: Callable[[np.ndarray], float],
    gradient: Callable[[np.ndarray], np.ndarray],
    hessian: Callable[[np.ndarray], sp.spmatrix],
    q0: np.ndarray,
    *,
    force_scale: float,
    rtol: float = 1e-9,
    max_iter: int = 30,
    linear_solver: str | LinearSolver = "auto",
    c1: float = 1e-4,
    max_backtracks: int = 30,
    roundoff: float = 1e-13,
) -> MinimizerResult:
    """Minimize U(q) by damped Newton.

    Parameters
    ----------
    energy, gradient, hessian : callable
        U(q) → float, ∇U(q) → (n,), ∇²U(q) → sparse (n, n), symmetric.
    q0 : ndarray, shape (n,)
        Starting point.
    force_scale : float
        Load magnitude used to make the gradient criterion relative (> 0).
    rtol : float
        Converged when ‖g‖₂ ≤ rtol · force_scale.
    max_iter : int
        Bound on Newton steps.
    linear_solver : str or LinearSolver
        Name passed to :func:`make_linear_solver`, or an instance (a fresh one per call: the
        frozen-factor PCG keeps its factor).

    Returns
    -------
    MinimizerResult
    """
    if not force_scale > 0:
        raise ValueError(f"force_scale must be > 0, got {force_scale!r}")
    solver = make_linear_solver(linear_solver) if isinstance(linear_solver, str) else linear_solver
    timings = {"hessian": 0.0, "linear": 0.0, "energy_grad": 0.0}
    t = time.perf_counter()
    q = np.array(q0, dtype=float)
    state = NewtonState(q=q, energy=float(energy(q)), grad=np.asarray(gradient(q), float), iteration=0)
    timings["energy_grad"] += time.perf_counter() - t
    history: list[dict] = []
    tol = rtol * force_scale
    message = "max_iter reached"
    converged = state.grad_norm <= tol
    if converged:
        message = "initial point satisfies the tolerance"
    while not converged and state.iteration < max_iter:
        t = time.perf_counter()
        H = hessian(state.q)
        timings["hessian"] += time.perf_counter() - t
        t = time.perf_counter()
        # Inexact Newton (Dembo–Eisenstat–Steihaug): relative accuracy η = ‖g‖/force_scale keeps quadratic
        # convergence; it is never made tighter than 0.1·rtol/r, which already puts the linearized residual
        # at 0.1·tol.
        r = state.grad_norm / force_scale
        eta = min(0.1, max(r, 0.1 * rtol / max(r, 1e-300)))
        p, info = solver.solve(H, -state.grad, rtol=eta)
        timings["linear"] += time.perf_counter() - t
        slope = float(state.grad @ p)
        descent = "newton"
        if not np.all(np.isfinite(p)) or slope >= 0.0:
            p = -state.grad
            slope = -float(state.grad @ state.grad)
            descent = "steepest"
        t = time.perf_counter()
        U0 = state.energy
        alpha, e_try, accepted = backtrack(energy, state.q, p, lambda a, U: U <= U0 + c1 * a * slope,
                                           max_backtracks)
        q_try = state.q + alpha * p
        roundoff_accept = False
        g_try = None
        if not accepted and descent == "newton" and -slope < roundoff * max(abs(state.energy), 1e-300):
            q_try = state.q + p
            e_try = float(energy(q_try))
            g_try = np.asarray(gradient(q_try), float)
            if np.linalg.norm(g_try) < state.grad_norm:
                accepted, roundoff_accept, alpha = True, True, 1.0
        if not accepted:
            timings["energy_grad"] += time.perf_counter() - t
            message = f"line search failed at step {state.iteration + 1} (slope {slope:.3e})"
            break
        if g_try is None:
            g_try = np.asarray(gradient(q_try), float)
        timings["energy_grad"] += time.perf_counter() - t
        state = NewtonState(q=q_try, energy=e_try, grad=g_try, iteration=state.iteration + 1)
        history.append(
            {
                "energy": state.energy,
                "residual": state.grad_norm / force_scale,
                "alpha": alpha,
                "descent": descent,
                "roundoff_accept": roundoff_accept,
                **info,
            }
        )
        if state.grad_norm <= tol:
            converged = True
            message = "converged"
    return MinimizerResult(
        q=state.q,
        energy=state.energy,
        converged=converged,
        iterations=state.iteration,
        residual=state.grad_norm / force_scale,
        message=message,
        history=tuple(history),
        timings=timings,
    )
