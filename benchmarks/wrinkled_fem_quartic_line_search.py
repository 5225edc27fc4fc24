"""Experiment: exact line minimization of the quartic U(q + a dq) in fem.newton.minimize.

Exact line minimization of the quartic U(q + α d) in place of the backtracking search.

The ad hoc script `quartic.py` of benchmarks/RESULTS_wrinkled_fem.md §9 (session of 2026-12-18; entered in
commits 3d3a29e and 19ea822), moved here verbatim (only put under a ``__main__`` guard, so that importing
it runs nothing).  Run from the repository root:

    [AMAX=8 MUUP=10 HIST=1] python benchmarks/wrinkled_fem_quartic_line_search.py LEVEL Y_PARITY [START]
        # §9: -1 ±1

NOTE: it drives (and some variants monkeypatch) the fem wrinkled solver's internals as they were in
that session; names or signatures may have moved since — check them against the commit above
(`git worktree add /tmp/wt <commit>`) before rerunning.  Heavy: minutes per solve on 2 cores.
"""
# ruff: noqa: E401, E501, E701, E702, E731 -- kept verbatim (an ad hoc script's style)
import math, sys, time, os
import numpy as np, scipy.sparse as sp
import solvers.fem.newton as N
import solvers.fem.wrinkled as W
from solvers.fem.linalg import SPDSolver
from solvers.api import Resolution, Scene
from solvers.fem.wrinkled.field import WrinkledField, wrinkle_count

if __name__ == "__main__":
    COUNT = {"ok": 0, "fail": 0, "t": 0.0, "U": 0, "fallback": 0}
    _orig = SPDSolver.factor
    def counted(self, K):
        t = time.perf_counter(); f = _orig(self, K); COUNT["t"] += time.perf_counter() - t
        COUNT["ok" if f is not None else "fail"] += 1
        return f
    SPDSolver.factor = counted
    AMAX = float(os.environ.get("AMAX", "8"))
    MUUP = float(os.environ.get("MUUP", "10"))

    def quartic_step(problem, q, dq, U0, c1, c2):
        """argmin_{0<a<=AMAX} of the exact quartic through U0, c1, c2 and U(1), U(2)."""
        U1 = problem.enthalpy(q + dq); U2 = problem.enthalpy(q + 2 * dq); COUNT["U"] += 2
        r1 = U1 - U0 - c1 - c2; r2 = U2 - U0 - 2 * c1 - 4 * c2
        # r1 = c3 + c4 ; r2 = 8 c3 + 16 c4
        c4 = (r2 - 8 * r1) / 8.0; c3 = r1 - c4
        roots = np.roots([4 * c4, 3 * c3, 2 * c2, c1])
        cands = [1.0, 2.0] + [float(r.real) for r in roots if abs(r.imag) < 1e-12 and 0 < r.real <= AMAX]
        poly = lambda a: U0 + c1 * a + c2 * a * a + c3 * a ** 3 + c4 * a ** 4
        a = min(cands, key=poly)
        if a == 1.0: return a, U1
        if a == 2.0: return a, U2
        COUNT["U"] += 1
        return a, problem.enthalpy(q + a * dq)

    def minimize(problem, q0, scale, *, energy_scale, rtol=N.RTOL, max_iterations=N.MAX_ITERATIONS,
                 deadline=None, solver=None, relax=None):
        solver = solver or SPDSolver()
        s = np.asarray(scale, float); S = sp.diags(s)
        q = np.array(q0, float)
        U = problem.enthalpy(q); mu = 0.0; history = []; message = ""; decrement = math.nan
        for it in range(max_iterations + 1):
            g = problem.gradient(q)
            Hs = sp.csr_matrix(S @ problem.hessian(q) @ S); gs = s * g
            eye = sp.identity(q.size, format="csr")
            factor = None; mu_try = mu
            while factor is None:
                factor = solver.factor(Hs + mu_try * eye if mu_try > 0 else Hs)
                if factor is None:
                    mu_try = N.MU_FIRST if mu_try == 0.0 else MUUP * mu_try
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
                q = q + dq; U = problem.enthalpy(q); alpha = 1.0
            else:
                c1 = -dec2; c2 = 0.5 * float(d @ (Hs @ d))
                alpha, U_new = quartic_step(problem, q, dq, U, c1, c2)
                if not U_new <= U + N.ARMIJO * alpha * c1:
                    COUNT["fallback"] += 1
                    alpha = 1.0
                    while True:
                        U_new = problem.enthalpy(q + alpha * dq)
                        if U_new <= U - N.ARMIJO * alpha * dec2 or alpha < 1e-10: break
                        alpha *= 0.5
                    if alpha < 1e-10: message = "ls failed"; break
                q = q + alpha * dq; U = U_new
            history.append({"U": U, "decrement": decrement, "mu": mu, "alpha": alpha})
            if alpha >= 1.0:
                mu = 0.0 if mu <= N.MU_FIRST else mu / (10.0 if alpha < 1.5 else 100.0)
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
    print(f"lev={lev} py={py} {start} its={cs.result.iterations} conv={cs.result.converged} wall={time.perf_counter()-t0:.1f} U={cs.energy:.13e} lam={lam:.4f} n={n} {COUNT}", flush=True)
    if os.environ.get("HIST"):
        for i, h in enumerate(cs.result.history):
            print(f"{i:3d} U-Ufin={h['U']-cs.energy: .3e} dec={h['decrement']:.2e} mu={h['mu']:.1e} alpha={h['alpha']:.3g}")
