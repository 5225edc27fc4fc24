"""Experiment: Shamanskii inner steps (reuse the factor) in fem.newton.minimize.

Shamanskii: INNER more steps with the same factor while each gains ≥ KEEP of the first.

The ad hoc script `sham.py` of benchmarks/RESULTS_wrinkled_fem.md §9 (session of 2026-12-18; entered in
commits 3d3a29e and 19ea822), moved here verbatim (only put under a ``__main__`` guard, so that importing
it runs nothing).  Run from the repository root:

    INNER=2 [KEEP=0.3 LT=8 TW=4e-5] python benchmarks/wrinkled_fem_shamanskii.py LEVEL Y_PARITY [START]
        # §9: INNER=0 (as is) and INNER=2, -1 ±1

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
    COUNT = {"ok": 0, "fail": 0, "t": 0.0, "inner": 0, "inner_ok": 0}
    _orig = SPDSolver.factor
    def counted(self, K):
        t = time.perf_counter(); f = _orig(self, K); COUNT["t"] += time.perf_counter() - t
        COUNT["ok" if f is not None else "fail"] += 1
        return f
    SPDSolver.factor = counted
    INNER = int(os.environ.get("INNER", "0"))
    KEEP = float(os.environ.get("KEEP", "0.3"))

    def line(problem, rx, q, dq, U, dec2):
        alpha = 1.0
        while True:
            q_new = rx(q + alpha * dq); U_new = problem.enthalpy(q_new)
            if U_new <= U - N.ARMIJO * alpha * dec2 or alpha < 1e-10: break
            alpha *= 0.5
        if alpha < 1e-10: return None
        if alpha == 1.0:
            for trial in N.EXPANSION:
                q_try = rx(q + trial * dq); U_try = problem.enthalpy(q_try)
                if U_try >= U_new: break
                alpha, U_new, q_new = trial, U_try, q_try
        return alpha, q_new, U_new

    def minimize(problem, q0, scale, *, energy_scale, rtol=N.RTOL, max_iterations=N.MAX_ITERATIONS,
                 deadline=None, solver=None, relax=None):
        solver = solver or SPDSolver()
        s = np.asarray(scale, float); S = sp.diags(s)
        q = np.array(q0, float); rx = relax or (lambda v: v); q = rx(q)
        U = problem.enthalpy(q); mu = 0.0; history = []; message = ""; decrement = math.nan
        for it in range(max_iterations + 1):
            g = problem.gradient(q)
            Hs = sp.csr_matrix(S @ problem.hessian(q) @ S); gs = s * g
            eye = sp.identity(q.size, format="csr")
            factor = None; mu_try = mu
            while factor is None:
                factor = solver.factor(Hs + mu_try * eye if mu_try > 0 else Hs)
                if factor is None:
                    mu_try = N.MU_FIRST if mu_try == 0.0 else 10.0 * mu_try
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
                q = rx(q + dq); U = problem.enthalpy(q); alpha = 1.0
            else:
                r = line(problem, rx, q, dq, U, dec2)
                if r is None: message = "ls failed"; break
                alpha, q_new, U_new = r
                drop0 = U - U_new
                q, U = q_new, U_new
                # Shamanskii: more steps with the same factor
                for _ in range(INNER if alpha >= 1.0 else 0):
                    COUNT["inner"] += 1
                    gs2 = s * problem.gradient(q)
                    d2 = -factor(gs2); dec22 = float(-(gs2 @ d2))
                    if dec22 <= 0: break
                    r2 = line(problem, rx, q, s * d2, U, dec22)
                    if r2 is None: break
                    a2, q2, U2 = r2
                    if U - U2 < KEEP * drop0:
                        if U2 < U: q, U = q2, U2
                        break
                    COUNT["inner_ok"] += 1
                    q, U = q2, U2
            history.append({"U": U, "decrement": decrement, "mu": mu, "alpha": alpha})
            if alpha >= 1.0:
                mu = 0.0 if mu <= N.MU_FIRST else mu / (10.0 if alpha == 1.0 else 100.0)
            elif alpha < 0.25:
                mu = max(N.MU_FIRST, 10.0 * mu)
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
    print(f"INNER={INNER} KEEP={KEEP} lev={lev} py={py} its={cs.result.iterations} conv={cs.result.converged} wall={time.perf_counter()-t0:.1f} U={cs.energy:.13e} lam={lam:.4f} n={n} {COUNT}", flush=True)
