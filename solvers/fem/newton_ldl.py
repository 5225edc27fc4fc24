"""Modified-LDLᵀ Newton: one numeric factorization per step, with negative curvature (opt-in).

The shifted Newton of ``solvers.fem.newton.minimize`` finds its shift μ by retrying Cholesky factors of
Ĥ + μI until one exists: 1.97 factorizations per step on the wrinkled benchmark level, 0.96 of them
failed (benchmarks/RESULTS_wrinkled_fem.md §11).  Here each step factors the scaled Hessian once,
indefinite or not, as P Ĥ Pᵀ = L D Lᵀ (CHOLMOD's simplicial LDLᵀ: no pivoting, so it exists whenever no
pivot vanishes), and steps along

    d = −Pᵀ L⁻ᵀ D̃⁻¹ L⁻¹ P ĝ,      D̃_k = max(|D_k|, δ·max|D|),

the Newton step of the positive definite L D̃ Lᵀ, which equals Ĥ where Ĥ is positive definite (D̃ = D):
a descent direction whatever the inertia — the modified-Cholesky idea of Gill & Murray (Nocedal &
Wright, *Numerical Optimization*, 2nd ed., Sec. 3.4, "modified symmetric indefinite factorization").
By Sylvester's law of inertia the number of D_k < 0 is the number of negative eigenvalues of Ĥ.  With
``negative_curvature`` the step is followed by a search along v = Pᵀ L⁻ᵀ e_k, k the most negative
D_k, for which vᵀ Ĥ v = D_k < 0 (Forsgren, Gill & Murray, SIAM J. Sci. Comput. 16, 139 (1995)): one more
triangular solve, no Lanczos.  Line search, expansion and convergence test as ``newton.minimize``;
converged only where D > 0 (Ĥ positive definite), δ² = −ĝᵀd then being the exact Newton decrement.
"""

from __future__ import annotations

import math
from typing import Any, Callable

import numpy as np
import scipy.sparse as sp

from solvers.fem.newton import (FULL_STEP_DECREMENT, MAX_ITERATIONS, RTOL, Energy, MinimizeResult,
                                line_search, negative_curvature_step, stop_reason)

__all__ = ["LDLFactor", "minimize_ldl", "DELTA"]

#: Floor of the modified pivots, relative to max|D| (a pivot below it counts as its magnitude floor).
DELTA = 1e-8


class LDLFactor:
    """P A Pᵀ = L D Lᵀ of a symmetric (possibly indefinite) sparse A by CHOLMOD's simplicial LDLᵀ, the
    symbolic analysis kept while the pattern (n, nnz) is unchanged.  Needs scikit-sparse."""

    def __init__(self) -> None:
        from sksparse.cholmod import analyze

        self._analyze = analyze
        self._symbolic: Any = None
        self._key: tuple[int, int] | None = None
        self.factorizations = 0
        self.failed = 0

    def factor(self, A: sp.spmatrix) -> Any | None:
        """The CHOLMOD factor of A, or None where a pivot vanished (CHOLMOD's error, counted)."""
        from sksparse.cholmod import CholmodError

        A = sp.csc_matrix(A)
        A.sort_indices()
        key = (A.shape[0], A.nnz)
        if self._symbolic is None or self._key != key:
            self._symbolic, self._key = self._analyze(A, mode="simplicial"), key
        self.factorizations += 1
        try:
            F = self._symbolic.cholesky(A)
            D = F.D()
        except CholmodError:
            self.failed += 1
            return None
        if not np.all(np.isfinite(D)) or np.any(D == 0.0):
            self.failed += 1
            return None
        return F


def modified_solve(F: Any, D: np.ndarray, b: np.ndarray, delta: float = DELTA) -> np.ndarray:
    """(L D̃ Lᵀ)⁻¹ applied in the unpermuted space: Pᵀ L⁻ᵀ D̃⁻¹ L⁻¹ P b, D̃ = max(|D|, δ max|D|)."""
    Dt = np.maximum(np.abs(D), delta * float(np.abs(D).max()))
    w = F.solve_L(F.apply_P(b), use_LDLt_decomposition=True)
    return F.apply_Pt(F.solve_Lt(w / Dt, use_LDLt_decomposition=True))


def curvature_direction(F: Any, D: np.ndarray) -> tuple[np.ndarray, float]:
    """(v, θ): v ∝ Pᵀ L⁻ᵀ e_k for the most negative pivot D_k, ‖v‖₂ = 1, θ = vᵀ Ĥ v = D_k/‖Pᵀ L⁻ᵀ e_k‖²."""
    k = int(np.argmin(D))
    e = np.zeros(D.size)
    e[k] = 1.0
    v = F.apply_Pt(F.solve_Lt(e, use_LDLt_decomposition=True))
    nv = float(np.linalg.norm(v))
    return v / nv, float(D[k]) / nv**2


def minimize_ldl(
    problem: Energy,
    q0: np.ndarray,
    scale: np.ndarray,
    *,
    energy_scale: float,
    rtol: float = RTOL,
    max_iterations: int = MAX_ITERATIONS,
    deadline: float | None = None,
    solver: Any = None,
    relax: Callable[[np.ndarray], np.ndarray] | None = None,
    negative_curvature: bool = False,
    **_ignored: Any,
) -> MinimizeResult:
    """Local minimizer of ``problem.enthalpy`` from q0 by modified-LDLᵀ Newton in p = q / scale (the
    module docstring); the arguments of ``newton.minimize`` (``solver`` is not used: the LDLᵀ factor is
    its own; the positive definite factor at the minimum is handed back for condition estimates)."""
    ldl = LDLFactor()
    s = np.asarray(scale, float)
    S = sp.diags(s)
    rx = relax if relax is not None else (lambda v: v)
    q = rx(np.array(q0, float))
    U = problem.enthalpy(q)
    history: list[dict[str, float]] = []
    message, decrement = "", math.nan
    for it in range(max_iterations + 1):
        gs = s * problem.gradient(q)
        Hs = sp.csr_matrix(S @ problem.hessian(q) @ S)
        F = ldl.factor(Hs)
        if F is None:
            message = f"LDLᵀ factorization broke down at iteration {it} (a zero pivot)"
            break
        D = F.D()
        n_neg = int((D < 0.0).sum())
        d = -modified_solve(F, D, gs)
        dec2 = float(-(gs @ d))
        if n_neg == 0:
            decrement = math.sqrt(max(dec2, 0.0) / energy_scale)
            if decrement <= rtol:
                history.append({"U": U, "decrement": decrement, "mu": 0.0, "alpha": 0.0, "negative": 0})
                return MinimizeResult(q, True, it, decrement, 0.0, "converged", U, history,
                                      lambda b, F=F: F(b), Hs, ldl.factorizations, ldl.failed)
        if message := stop_reason(it, max_iterations, deadline, decrement):
            break
        full = n_neg == 0 and dec2 <= FULL_STEP_DECREMENT * energy_scale
        q, U, alpha = line_search(problem, rx, q, U, s * d, dec2, full)
        if alpha < 1e-10:
            message = f"line search failed at iteration {it} (decrement {decrement:.1e}, {n_neg} negative)"
            break
        nc_t = 0.0
        if negative_curvature and n_neg > 0:
            v, theta = curvature_direction(F, D)
            if theta < 0.0:
                q, U, nc_t = negative_curvature_step(problem, rx, q, U, s * v, np.abs(q / s).max())
        history.append({"U": U, "decrement": decrement, "mu": 0.0, "alpha": alpha, "negative": n_neg,
                        "nc": nc_t})
    return MinimizeResult(q, False, len(history), decrement, 0.0, message, U, history,
                          factorizations=ldl.factorizations, failed_factorizations=ldl.failed)
