"""Experiment: lagged-factor PCG (inexact Newton) in the PD phase.

The lagged factor as a PCG preconditioner at μ = 0 (inexact Newton, forcing term min(0.1, √δ)).
§7's second PCG row ("PCG also at μ > 0") is this script changed as §7 says, not a separate file.

The ad hoc script `pcg.py` of benchmarks/RESULTS_wrinkled_fem.md §7 (session of 2026-12-15, idle machine;
the numbers entered in commit 09d8c6d, the script in b145a9e), moved here verbatim (only put under a
``__main__`` guard, so that importing it runs nothing).  Run from the repository root:

    [MAXIT=25 AGE=8] python benchmarks/wrinkled_fem_lagged_pcg.py LEVEL [EPS/1e-6]   # §7: LEVEL = -1

NOTE: it drives (and some variants monkeypatch) the fem wrinkled solver's internals as they were in
that session; names or signatures may have moved since — check them against the commit above
(`git worktree add /tmp/wt <commit>`) before rerunning.  Heavy: minutes per solve on 2 cores.
"""
# ruff: noqa: E401, E501, E701, E702 -- kept verbatim (an ad hoc script's style)
import math, sys, time, os
import numpy as np, scipy.sparse as sp
import solvers.fem.newton as N
import solvers.fem.wrinkled as W
from solvers.fem.linalg import SPDSolver
from solvers.api import Resolution, Scene

if __name__ == "__main__":
    COUNT = {"ok": 0, "fail": 0, "t": 0.0, "pcg": 0, "pcg_its": 0, "pcg_fail": 0, "tp": 0.0}
    _orig = SPDSolver.factor
    def counted(self, K):
        t = time.perf_counter(); f = _orig(self, K); COUNT["t"] += time.perf_counter() - t
        COUNT["ok" if f is not None else "fail"] += 1
        return f
    SPDSolver.factor = counted
    MAXIT = int(os.environ.get("MAXIT", "25")); AGE = int(os.environ.get("AGE", "8"))

    def pcg(A, b, M, rtol, maxiter):
        """Preconditioned CG for A x = b (x0 = 0); None on negative curvature or no convergence."""
        x = np.zeros_like(b); r = b.copy(); z = M(r); p = z.copy(); rz = r @ z; nb = math.sqrt(b @ M(b)) if False else math.sqrt(rz)
        for k in range(maxiter):
            Ap = A @ p; pAp = p @ Ap
            if pAp <= 0: return None, k
            a = rz / pAp; x += a * p; r -= a * Ap
            z = M(r); rz_new = r @ z
            if math.sqrt(max(rz_new, 0)) <= rtol * nb: return x, k + 1
            p = z + (rz_new / rz) * p; rz = rz_new
        return None, maxiter

    def minimize(problem, q0, scale, *, energy_scale, rtol=N.RTOL, max_iterations=N.MAX_ITERATIONS,
                 deadline=None, solver=None, relax=None):
        solver = solver or SPDSolver()
        s = np.asarray(scale, float); S = sp.diags(s)
        q = np.array(q0, float); rx = relax or (lambda v: v); q = rx(q)
        U = problem.enthalpy(q); mu = 0.0; history = []; message = ""; decrement = math.nan
        lag = None; age = 0
        for it in range(max_iterations + 1):
            g = problem.gradient(q)
            Hs = sp.csr_matrix(S @ problem.hessian(q) @ S); gs = s * g
            eye = sp.identity(q.size, format="csr")
            d = None
            if mu == 0.0 and lag is not None and age < AGE:
                t = time.perf_counter()
                # forcing term: relative residual (in the M-norm) min(0.1, sqrt(decrement))
                eta = min(0.1, math.sqrt(decrement)) if math.isfinite(decrement) else 0.1
                d, k = pcg(Hs, -gs, lag, eta, MAXIT)
                COUNT["tp"] += time.perf_counter() - t; COUNT["pcg_its"] += k
                if d is None:
                    COUNT["pcg_fail"] += 1
                else:
                    COUNT["pcg"] += 1; age += 1
                    dec2 = float(-(gs @ d)); decrement = math.sqrt(max(dec2, 0.0) / energy_scale)
                    if decrement <= 10 * rtol:
                        d = None  # confirm with an exact factorization
            if d is None:
                factor = None; mu_try = mu
                while factor is None:
                    factor = solver.factor(Hs + mu_try * eye if mu_try > 0 else Hs)
                    if factor is None:
                        mu_try = N.MU_FIRST if mu_try == 0.0 else 10.0 * mu_try
                        if mu_try > 1e12: break
                if factor is None:
                    message = "no positive definite shift found"; break
                mu = mu_try
                d = -factor(gs); dec2 = float(-(gs @ d))
                if mu == 0.0:
                    lag, age = factor, 0
                    decrement = math.sqrt(max(dec2, 0.0) / energy_scale)
                    if decrement <= rtol:
                        history.append({"U": U, "decrement": decrement, "mu": 0.0, "alpha": 0.0})
                        return N.MinimizeResult(q, True, it, decrement, 0.0, "converged", U, history, factor, Hs)
                else:
                    lag = None
            if it == max_iterations:
                message = "not converged"; break
            dq = s * d; alpha = 1.0
            if mu == 0.0 and dec2 <= N.FULL_STEP_DECREMENT * energy_scale:
                q = rx(q + dq); U = problem.enthalpy(q)
            else:
                while True:
                    q_new = rx(q + alpha * dq); U_new = problem.enthalpy(q_new)
                    if U_new <= U - N.ARMIJO * alpha * dec2 or alpha < 1e-10: break
                    alpha *= 0.5
                if alpha < 1e-10:
                    message = "line search failed"; break
                if alpha == 1.0:
                    for trial in N.EXPANSION:
                        q_try = rx(q + trial * dq); U_try = problem.enthalpy(q_try)
                        if U_try >= U_new: break
                        alpha, U_new, q_new = trial, U_try, q_try
                q = q_new; U = U_new
            history.append({"U": U, "decrement": decrement, "mu": mu, "alpha": alpha})
            if alpha >= 1.0:
                mu = 0.0 if mu <= N.MU_FIRST else mu / (10.0 if alpha == 1.0 else 100.0)
            elif alpha < 0.25:
                mu = max(N.MU_FIRST, 10.0 * mu)
        return N.MinimizeResult(q, False, len(history), decrement, mu, message, U, history)

    W.class_solve.minimize = W.certificate.minimize = minimize  # read where it is called
    lev = int(sys.argv[1])
    scene = Scene.from_thickness(4e-5, T=0.01, nu=0.4, state='wrinkled', L=8.0) if len(sys.argv) < 3 else \
        Scene(state="wrinkled", eps=float(sys.argv[2]) * 1e-6, T=0.01, nu=0.4, L=8.0)
    t0 = time.perf_counter()
    sol = W.solve_wrinkled(scene, Resolution("ci", lev))
    wall = time.perf_counter() - t0
    d = sol.diagnostics
    print(f"PCG MAXIT={MAXIT} AGE={AGE} lev={lev} wall={wall:.1f} conv={sol.meta.converged} "
          f"its_even={d.get('iterations_y_even')} its_odd={d.get('iterations_y_odd')} {COUNT} "
          f"U={sol.energy:.13e} branches={[ (b.label[-9:], round(b.energy,13), round(b.wavelength,5)) for b in sol.branches]}")
