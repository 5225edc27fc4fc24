r"""Negative-curvature Newton method for the non-convex, degenerate zero-bending (TFT) energy.

Problem: minimize U(q) whose exact Hessian K(q) is indefinite at the planar saddle (geometric stiffness
g Sg with S_yy < 0) and nearly singular at the folded minimum (mesh-scale folds can slide at almost no
cost).  Method (Nocedal & Wright, *Numerical Optimization*, §3.4 "Newton's method with Hessian
modification" and §4.5/§6 negative-curvature directions; Moré & Sorensen, Math. Prog. Study 1984):

* **Newton step** with the PSD tension-field Hessian K⁺ (:mod:`solvers.dmesh.stretching_hessian`, Eq. H2)
and a
  Levenberg–Marquardt regularization,

      (K⁺ + μ D) p = −g,      D = diag(K⁺),                                                 (M1)

  followed by an Armijo backtracking line search on U (every accepted step strictly decreases U).
  μ adapts: ÷4 after a full step (α = 1), ×4 after a damped one, within [μ_min, μ_max].
  When the residual stalls and λ_min(K, M) is negative but above −κ (a weakly unstable fold mode that K⁺
  cannot see), the method switches to inertia-correcting Newton on the exact Hessian (Nocedal & Wright
  Alg. 3.3), (K + τM) p = −g with τ = 2|λ_min| (×4 whenever the Cholesky factorization reports K + τM
  indefinite, ÷2 after full steps down to that floor).
  NOTE: the regularization μD is what makes (M1) solvable where K⁺ is singular (z-modes varying only
  across the folds, in the wrinkled zone where S₊ ≈ σ_xx e_x e_x); it only changes the path, not the
  stationary point.
* **Negative-curvature step** when the gradient criterion is met, when Newton cannot decrease U, or when
  the residual has not halved for ``stall_steps`` steps (a slow drift along clamped negative curvature): the
  lowest eigenpair of the mass-weighted pencil K d = λ M d (M: lumped vertex areas) is found by LOBPCG
  (Knyazev 2001) preconditioned with the factor of (M1).  If λ < −κ, the step q + α d (sign with
  g·d ≤ 0) is taken with the curvilinear sufficient decrease U(q + αd) ≤ U(q) + c₁(α g·d + ½ α² λ);
  α starts where max|α d| equals ``nc_length`` and is halved/doubled.  This is how the method leaves the
  exactly planar saddle (g = 0) and why a plain descent that "falls back to the flat saddle" cannot stop
  there: a stationary point is accepted only if λ_min ≥ −κ.

Convergence: ‖g‖₂ ≤ rtol · force_scale **and** λ_min(K, M) ≥ −κ (second-order check).
:func:`second_order_check` is that check on its own (used on the full sheet after a symmetry-reduced solve).
NOTE: LOBPCG's λ is a Rayleigh–Ritz value, an upper bound of λ_min that is sharp only when its residual
(``info["residual"]``) is small; the check is as good as that convergence.  Iterations and
wall time are bounded; the result says honestly which criterion failed.
"""

from __future__ import annotations

import time
from typing import Callable

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from solvers.api import budget_clock
from solvers.dmesh.newton import MinimizerResult, backtrack
from solvers.dmesh.spd_factor import SPDFactor

__all__ = ["lowest_eigenpair", "nc_newton_minimize", "second_order_check"]


class _DiagShift:
    """K + diag(v) for matrices of one CSR pattern that holds the full diagonal: a copy of the data with
    v added at the cached diagonal positions (no sparse addition, same sorted pattern); a sparse addition
    for any other matrix."""

    def __init__(self) -> None:
        self._indices: np.ndarray | None = None
        self._pos: np.ndarray | None = None

    def __call__(self, K: sp.spmatrix, v: np.ndarray) -> sp.spmatrix:
        if not (sp.isspmatrix_csr(K) and K.has_sorted_indices):
            return K + sp.diags(v)
        if self._indices is not K.indices:
            n = K.shape[0]
            rows = np.repeat(np.arange(n), np.diff(K.indptr))
            pos = np.flatnonzero(K.indices == rows)
            self._indices, self._pos = K.indices, (pos if pos.size == n else None)
        if self._pos is None:
            return K + sp.diags(v)
        data = K.data.copy()
        data[self._pos] += v
        A = sp.csr_matrix((data, K.indices, K.indptr), shape=K.shape)
        A.has_sorted_indices = True
        return A


def lowest_eigenpair(
    K: sp.spmatrix,
    mass: np.ndarray,
    precond: Callable[[np.ndarray], np.ndarray],
    rng: np.random.Generator,
    k: int = 3,
    tol: float = 1e-6,
    maxiter: int = 150,
    X0: np.ndarray | None = None,
) -> tuple[float, np.ndarray, dict]:
    """Lowest eigenpair of K d = λ M d, M = diag(mass), by preconditioned LOBPCG (block size k).

    Returns
    -------
    lam : float
    d : ndarray, shape (n,), M-normalized (dᵀ M d = 1)
    info : dict (block size, iterations bound, residual norm ‖K d − λ M d‖ / ‖M d‖)
    """
    n = K.shape[0]
    X = rng.standard_normal((n, k)) if X0 is None else np.column_stack([X0, rng.standard_normal((n, k - 1))])
    B = sp.diags(mass)

    def apply(R: np.ndarray) -> np.ndarray:
        R = np.asarray(R)
        if R.ndim == 1:
            return precond(R)
        return np.column_stack([precond(R[:, j]) for j in range(R.shape[1])])

    Mop = spla.LinearOperator((n, n), matvec=apply, matmat=apply, dtype=float)
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # LOBPCG warns when it stops at maxiter; we report the residual
        lam, V = spla.lobpcg(K, X, B=B, M=Mop, largest=False, tol=tol, maxiter=maxiter)
    j = int(np.argmin(lam))
    d = V[:, j]
    d = d / np.sqrt(float(d @ (mass * d)))
    r = K @ d - lam[j] * (mass * d)
    res = float(np.linalg.norm(r) / np.linalg.norm(mass * d))
    return float(lam[j]), d, {"block": k, "residual": res}


def second_order_check(
    K: sp.spmatrix, Kp: sp.spmatrix, mass: np.ndarray, rng: np.random.Generator, mu: float = 1e-3,
) -> tuple[float, np.ndarray, dict]:
    """λ_min(K, M) by :func:`lowest_eigenpair`, preconditioned with a factor of K⁺ + μ diag(K⁺) as (M1).

    μ only shapes the preconditioner; the eigenvalue is that of the exact pencil (K, M).
    """
    Dg = Kp.diagonal()
    Dg = np.maximum(Dg, 1e-12 * float(np.mean(np.abs(Dg))))
    chol = SPDFactor()
    while True:
        try:
            solve = chol.factor(Kp + sp.diags(mu * Dg))
            break
        except np.linalg.LinAlgError:
            mu *= 10.0
    return lowest_eigenpair(K, mass, solve, rng)


def nc_newton_minimize(
    energy: Callable[[np.ndarray], float],
    gradient: Callable[[np.ndarray], np.ndarray],
    hessians: Callable[[np.ndarray], tuple[sp.spmatrix, sp.spmatrix]],
    q0: np.ndarray,
    mass: np.ndarray,
    *,
    force_scale: float,
    nc_tol: float,
    nc_length: float,
    rtol: float = 1e-8,
    max_iter: int = 300,
    time_limit: float = 120.0,
    mu0: float = 1e-3,
    mu_min: float = 1e-10,
    mu_max: float = 1e4,
    c1: float = 1e-4,
    max_backtracks: int = 40,
    seed: int = 0,
    stall_steps: int = 8,
    strict_spd: bool = False,
    shift_memory: bool = False,
    expand_indefinite: bool = False,
    trust_shift: bool = False,
    trust_floor: float = 1.0,
    seek: bool = False,
) -> MinimizerResult:
    """Minimize U by modified Newton (M1) with negative-curvature steps; see the module docstring.

    Parameters
    ----------
    energy, gradient : callable
        U(q) and ∇U(q).
    hessians : callable
        q → (K, K⁺): exact Hessian and its PSD modification on one sparsity pattern.
    q0 : ndarray, shape (n,)
    mass : ndarray, shape (n,)
        Lumped mass (reference vertex area per dof) of the eigen check K d = λ M d.
    force_scale : float
        Load magnitude of the gradient criterion ‖g‖ ≤ rtol · force_scale.
    nc_tol : float
        κ: λ_min ≥ −κ counts as "no negative curvature".
    nc_length : float
        Initial max-norm length of a negative-curvature step.
    max_iter, time_limit : int, float
        Bounds on steps (of both kinds) and on this thread's CPU seconds (``solvers.api.budget_clock``).
    stall_steps : int
        A negative-curvature check is also made when the residual has not halved for this many steps.
    strict_spd : bool
        Factorizations that are not positive definite raise (:class:`SPDFactor` ``strict``), so that μ and τ
        grow until the Newton matrix is positive definite (the wrinkled state); False keeps CHOLMOD's
        default mode.
    shift_memory : bool
        One numeric factorization per step (issue 19): the shift (μ of (M1), or τ) of a step whose first
        factorization failed (the matrix was indefinite at the smaller shift) is kept for the next step
        instead of being divided by 4 and failing again; τ of the inertia-correcting phase has no floor
        (it goes down to plain Newton on K).
    expand_indefinite : bool
        Where the step needed μ above a value that failed (the Hessian is indefinite), a full Newton step
        that decreases U is doubled while U keeps decreasing (the shifted Newton step is dominated by
        the direction of negative curvature, so the escape from a saddle is not capped at α = 1).
    seek : bool
        After the Armijo step α, one more energy evaluation at the minimum of the parabola through U(0),
        g·p and U(α) (within [α/4, 4α]), taken if lower: a line search that seeks the minimum along the
        Newton direction, as Surface Evolver's ``hessian_seek``.
    trust_shift : bool
        In the inertia-correcting phase, τ of (K + τM) p = −g follows the gain ratio of the full step
        (a Levenberg–Marquardt trust region, Nielsen's update) instead of α of the line search; the update
        starts from at least ``trust_floor`` × κ.

    ``timings["n_factor"]`` counts the numeric factorizations (failed ones included).
    """
    t0 = time.perf_counter()
    c0 = budget_clock()  # the time limit counts this thread's CPU time (solvers.api.budget_clock)
    rng = np.random.default_rng(seed)
    timings = {"hessian": 0.0, "factor": 0.0, "energy_grad": 0.0, "eigen": 0.0, "n_factor": 0.0}
    hold = False  # shift_memory: the last factorization needed a larger shift, so keep it for the next step
    nu_lm = 2.0  # growth factor of τ after a step the model did not predict (trust_shift)
    shifted = _DiagShift()
    chol = SPDFactor(strict=strict_spd)
    q = np.array(q0, float)
    U = float(energy(q))
    g = np.asarray(gradient(q), float)
    tol = rtol * force_scale
    mu = mu0
    history: list[dict] = []
    n_nc = 0
    lam_min = float("nan")
    converged = False
    message = "max_iter reached"
    X_prev: np.ndarray | None = None
    it = 0
    r_best, it_best, it_last_nc = float(np.linalg.norm(g)), 0, -stall_steps
    tau: float | None = None  # shift of the inertia-correcting phase (None: tension-field Hessian K⁺)
    tau_floor = 0.0
    tau_max = 1e3 * nc_tol
    while it < max_iter:
        if budget_clock() - c0 > time_limit:
            message = f"time limit {time_limit:.0f} s (CPU) reached"
            break
        t = time.perf_counter()
        K, Kp = hessians(q)
        timings["hessian"] += time.perf_counter() - t
        Dg = Kp.diagonal()
        Dg = np.maximum(Dg, 1e-12 * float(np.mean(np.abs(Dg))))
        t = time.perf_counter()
        solve = None
        indefinite = False
        while solve is None and tau is not None:
            try:  # inertia-correcting Newton on the exact Hessian: K + τM must be positive definite
                timings["n_factor"] += 1
                solve = chol.factor(shifted(K, tau * mass) if tau > 0.0 else K)
            except np.linalg.LinAlgError:
                indefinite = True
                tau = 4.0 * tau if tau > 0.0 else 1e-3 * nc_tol
                if tau > tau_max:
                    tau = None
        while solve is None:
            try:
                timings["n_factor"] += 1
                solve = chol.factor(shifted(Kp, mu * Dg))
            except np.linalg.LinAlgError:
                indefinite = True
                mu = min(10.0 * mu, mu_max)
        # the inertia of this step decides the next shift: a factorization that failed keeps the shift
        # that succeeded for the next step (no μ/4 or τ/4 probe that would fail again)
        hold = shift_memory and indefinite
        timings["factor"] += time.perf_counter() - t
        gnorm = float(np.linalg.norm(g))
        # Stall: no halving of the residual over ``stall_steps`` Newton steps — the signature of a slow
        # escape along a direction of negative curvature that K⁺ has clamped away.
        stalled = it - it_best >= stall_steps and it - it_last_nc >= stall_steps
        take_nc = gnorm <= tol or stalled
        if not take_nc:
            p = -solve(g)
            slope = float(g @ p)
            t = time.perf_counter()
            U0 = U
            rho = float("nan")
            if trust_shift and tau is not None:
                # gain ratio of the full step against the quadratic model of the exact Hessian
                U_full = float(energy(q + p))
                pred = slope + 0.5 * float(p @ (K @ p))
                rho = (U_full - U0) / pred if pred < 0.0 else -1.0
            alpha, U_try, accepted = backtrack(energy, q, p, lambda a, Ut: Ut <= U0 + c1 * a * slope,
                                               max_backtracks)
            alpha_ls = alpha  # the Armijo step: what μ and τ adapt to
            if seek and accepted and slope < 0.0:
                # the minimum of the parabola through U(0), U'(0) = g·p and U(α) (Surface Evolver's
                # hessian_seek seeks the minimum along the Newton direction; Nocedal & Wright §3.5)
                curv = (U_try - U0 - alpha * slope) / alpha**2
                if curv > 0.0:
                    a_star = min(max(-slope / (2.0 * curv), 0.25 * alpha), 4.0 * alpha)
                    if abs(a_star - alpha) > 0.1 * alpha:
                        U_star = float(energy(q + a_star * p))
                        if np.isfinite(U_star) and U_star < U_try:
                            alpha, U_try = a_star, U_star
            if expand_indefinite and indefinite and accepted and alpha == 1.0:
                for _ in range(10):  # along negative curvature: longer while U keeps decreasing
                    U_big = float(energy(q + 2.0 * alpha * p))
                    if not U_big < U_try:
                        break
                    alpha, U_try = 2.0 * alpha, U_big
            timings["energy_grad"] += time.perf_counter() - t
            if accepted and slope < 0.0:
                q = q + alpha * p
                U = U_try
                g = np.asarray(gradient(q), float)
                mode = "newton" if tau is None else "shifted_newton"
                if tau is None:
                    if alpha_ls >= 1.0:
                        mu = mu if hold else max(mu / 4.0, mu_min)
                    else:
                        mu = min(mu * 4.0, mu_max)
                elif trust_shift:
                    # Levenberg–Marquardt update of τ from the gain ratio ρ of the full step (Nielsen 1999,
                    # Madsen, Nielsen & Tingleff, "Methods for non-linear least squares problems" §3.2):
                    # τ ← τ·max(⅓, 1 − (2ρ − 1)³) if ρ > 0, else τ ← τ·ν, ν ← 2ν.  A full Newton step that
                    # the quadratic model predicts badly (the soft pattern modes) raises τ instead of being
                    # halved by the line search step after step.
                    t_ref = max(tau, trust_floor * nc_tol)
                    if rho > 0.0:
                        tau = t_ref * max(1.0 / 3.0, 1.0 - (2.0 * rho - 1.0) ** 3)
                        nu_lm = 2.0
                    else:
                        tau = t_ref * nu_lm
                        nu_lm *= 2.0
                    if tau < 1e-6 * nc_tol:
                        tau = 0.0
                    if tau > tau_max:
                        tau = None
                elif shift_memory:
                    # no floor: τ follows the current inertia down to 0 (plain Newton on K, which a
                    # successful strict Cholesky proves positive definite) — the floor 2|λ_min| of an
                    # earlier state kept the soft (pattern-phase) modes damped for ~100 steps at
                    # t/W = 4e-5 (benchmarks/RESULTS_wrinkled_dmesh.md §6)
                    if alpha_ls >= 1.0:
                        tau = tau if hold else 0.25 * tau
                    else:
                        tau = max(4.0 * tau, 1e-3 * nc_tol)
                    if tau < 1e-6 * nc_tol:
                        tau = 0.0
                    if tau > tau_max:
                        tau = None
                else:
                    tau = max(0.5 * tau, tau_floor) if alpha_ls >= 1.0 else 4.0 * tau
                    if tau > tau_max:
                        tau = None
                it += 1
                r_now = float(np.linalg.norm(g))
                if r_now <= 0.5 * r_best:
                    r_best, it_best = r_now, it
                history.append({"kind": mode, "energy": U, "residual": float(np.linalg.norm(g)) / force_scale,
                                "alpha": alpha, "mu": mu, "indefinite": indefinite, "tau": tau, "rho": rho})
                continue
            # Newton could not decrease U (round-off level or a flat direction): look for negative curvature.
            take_nc = True
        # ---- second-order check / negative-curvature step
        t = time.perf_counter()
        lam, d, info = lowest_eigenpair(K, mass, solve, rng, X0=X_prev)
        timings["eigen"] += time.perf_counter() - t
        X_prev = d
        lam_min = lam
        it_last_nc = it
        if lam >= -nc_tol:
            if stalled and gnorm > tol:
                # A slow drift along curvature too weak for a negative-curvature step (|λ| < κ), or a
                # genuinely slow approach: switch to inertia-correcting Newton on the exact Hessian,
                # (K + τM) p = −g with τ just above −λ_min, which amplifies a weakly unstable mode by
                # ≈ τ/(τ − |λ|) per step instead of 1 + |λ|/c⁺.
                tau_floor = 2.0 * max(-lam, 0.0) + 1e-3 * nc_tol
                tau = tau_floor
                continue
            if gnorm <= tol:
                converged = True
                message = "converged (gradient criterion and λ_min ≥ −κ)"
            else:
                message = (f"line search failed at step {it + 1} with no negative curvature "
                           f"(λ_min = {lam:.3e})")
            break
        gd = float(g @ d)
        if gd > 0.0:
            d = -d
            gd = -gd
        alpha = nc_length / float(np.max(np.abs(d)))
        t = time.perf_counter()
        U0 = U
        # curvilinear sufficient decrease along the negative-curvature direction
        alpha, U_try, accepted = backtrack(
            energy, q, d, lambda a, Ut: Ut <= U0 + c1 * (a * gd + 0.5 * a * a * lam), max_backtracks, alpha)
        if accepted:  # expand while the decrease keeps improving (the flat saddle is far from the folds)
            for _ in range(20):
                U_big = float(energy(q + 2.0 * alpha * d))
                if not U_big < U_try:
                    break
                alpha, U_try = 2.0 * alpha, U_big
        timings["energy_grad"] += time.perf_counter() - t
        if not accepted:
            message = f"negative-curvature step failed at step {it + 1} (λ_min = {lam:.3e})"
            break
        q = q + alpha * d
        U = U_try
        g = np.asarray(gradient(q), float)
        n_nc += 1
        it += 1
        r_best, it_best = float(np.linalg.norm(g)), it
        tau = None  # back to the tension-field Hessian after a large move
        history.append({"kind": "negative_curvature", "energy": U,
                        "residual": float(np.linalg.norm(g)) / force_scale,
                        "alpha": alpha, "lambda": lam, "eig_residual": info["residual"]})
    timings["total"] = time.perf_counter() - t0
    return MinimizerResult(
        q=q, energy=U, converged=converged, iterations=it, residual=float(np.linalg.norm(g)) / force_scale,
        message=message, history=tuple(history), timings=timings, lambda_min=lam_min, n_nc_steps=n_nc,
    )
