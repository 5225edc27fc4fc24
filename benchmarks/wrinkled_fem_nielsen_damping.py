"""Experiment: Levenberg–Marquardt damping by the gain ratio (Nielsen 1999) in fem.newton.minimize.

Levenberg–Marquardt damping by the gain ratio (Nielsen 1999) in place of the shift schedule.

The ad hoc script `nielsen.py` of benchmarks/RESULTS_wrinkled_fem.md §9 (session of 2026-12-18; entered in
commits 3d3a29e and 19ea822), moved here verbatim (only put under a ``__main__`` guard, so that importing
it runs nothing).  Run from the repository root:

    [FAILUP=4 EXPAND=1] python benchmarks/wrinkled_fem_nielsen_damping.py LEVEL Y_PARITY [START]   # §9: -1 ±1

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
from solvers.fem.wrinkled.field import WrinkledField, wrinkle_count

if __name__ == "__main__":
    COUNT = {"ok": 0, "fail": 0, "t": 0.0, "rej": 0}
    _orig = SPDSolver.factor
    def counted(self, K):
        t = time.perf_counter(); f = _orig(self, K); COUNT["t"] += time.perf_counter() - t
        COUNT["ok" if f is not None else "fail"] += 1
        return f
    SPDSolver.factor = counted
    FAILUP = float(os.environ.get("FAILUP", "4"))
    EXPAND = int(os.environ.get("EXPAND", "1"))

    def minimize(problem, q0, scale, *, energy_scale, rtol=N.RTOL, max_iterations=N.MAX_ITERATIONS,
                 deadline=None, solver=None, relax=None):
        solver = solver or SPDSolver()
        s = np.asarray(scale, float); S = sp.diags(s)
        q = np.array(q0, float)
        U = problem.enthalpy(q); mu = 0.0; history = []; message = ""; decrement = math.nan
        nu = 2.0
        fresh = True
        for it in range(max_iterations + 1):
            if fresh:
                g = problem.gradient(q)
                Hs = sp.csr_matrix(S @ problem.hessian(q) @ S); gs = s * g
            eye = sp.identity(q.size, format="csr")
            factor = None; mu_try = mu
            while factor is None:
                factor = solver.factor(Hs + mu_try * eye if mu_try > 0 else Hs)
                if factor is None:
                    mu_try = N.MU_FIRST if mu_try == 0.0 else FAILUP * mu_try
                    if mu_try > 1e12: break
            if factor is None:
                message = "no pd"; break
            mu = mu_try
            d = -factor(gs); dec2 = float(-(gs @ d))
            if mu == 0.0:
                decrement = math.sqrt(max(dec2, 0.0) / energy_scale)
                if decrement <= rtol:
                    history.append({"U": U, "decrement": decrement, "mu": 0.0, "alpha": 0.0})
                    return N.MinimizeResult(q, True, it, decrement, 0.0, "converged", U, history, factor, Hs)
            if it == max_iterations:
                message = "maxit"; break
            dq = s * d
            if mu == 0.0 and dec2 <= N.FULL_STEP_DECREMENT * energy_scale:
                q = q + dq; U = problem.enthalpy(q); alpha = 1.0; fresh = True
            else:
                pred = -dec2 + 0.5 * float(d @ (Hs @ d))  # model change (< 0)
                U_new = problem.enthalpy(q + dq)
                rho = (U_new - U) / pred if pred < 0 else -1.0
                alpha = 1.0
                if rho > 0 and U_new < U:
                    if EXPAND:
                        for trial in N.EXPANSION:
                            U_try = problem.enthalpy(q + trial * dq)
                            if U_try >= U_new: break
                            alpha, U_new = trial, U_try
                    q = q + alpha * dq; U = U_new; fresh = True
                    mu = mu * max(1/3, 1 - (2*rho - 1)**3) if mu > 0 else 0.0
                    if mu < N.MU_FIRST: mu = 0.0
                    nu = 2.0
                else:
                    COUNT["rej"] += 1
                    mu = max(N.MU_FIRST, mu * nu); nu *= 2; fresh = False; alpha = 0.0
            history.append({"U": U, "decrement": decrement, "mu": mu, "alpha": alpha})
        return N.MinimizeResult(q, False, len(history), decrement, mu, message, U, history)

    W.class_solve.minimize = W.certificate.minimize = minimize  # read where it is called
    lev = int(sys.argv[1]); py = int(sys.argv[2]); start = sys.argv[3] if len(sys.argv) > 3 else "default"
    L = float(os.environ.get("LT", "8")); tw = float(os.environ.get("TW", "4e-5"))
    scene = Scene.from_thickness(tw, T=0.01, nu=0.4, state='wrinkled', L=L, start=start)
    mesh = W.wrinkle_nodes(scene.L, Resolution('ci', lev))
    t0 = time.perf_counter()
    cs = W.solve_class(scene, [mesh], py)
    f = WrinkledField(mesh[0], mesh[1], cs.raw, scene.nu)
    lam, n = wrinkle_count(*f.center_profile())
    print(f"FAILUP={FAILUP} EXPAND={EXPAND} lev={lev} py={py} {start} its={cs.result.iterations} conv={cs.result.converged} wall={time.perf_counter()-t0:.1f} U={cs.energy:.13e} lam={lam:.4f} n={n} {COUNT}", flush=True)
