"""Experiment: seed with the planar-compression envelope: zeta0 = sqrt(max(0,-sigma_yy_planar)) * wave(k y).

A start with the planar compression as envelope, ζ₀ = (−σ_yy)^POW cos(2πK y).

The ad hoc script `env.py` of benchmarks/RESULTS_wrinkled_fem.md §9 (session of 2026-12-18; entered in
commits 3d3a29e and 19ea822), moved here verbatim (only put under a ``__main__`` guard, so that importing
it runs nothing).  Run from the repository root:

    K=9 [POW=0.5 TW=4e-5 LT=8] python benchmarks/wrinkled_fem_envelope_start.py LEVEL Y_PARITY   # §9: -1 1

NOTE: it drives (and some variants monkeypatch) the fem wrinkled solver's internals as they were in
that session; names or signatures may have moved since — check them against the commit above
(`git worktree add /tmp/wt <commit>`) before rerunning.  Heavy: minutes per solve on 2 cores.
"""
# ruff: noqa: E401, E501, E702 -- kept verbatim (an ad hoc script's style)
import sys, time, os, math
import numpy as np
import solvers.fem.wrinkled as W
import solvers.fem.wrinkled.starts as WS
from solvers.fem.wrinkled.field import WrinkledField, wrinkle_count
from solvers.api import Resolution, Scene

if __name__ == "__main__":
    K = float(os.environ.get("K", "9")); POW = float(os.environ.get("POW", "0.5"))
    _seed = WS.seed_zeta
    def seed_zeta(problem, start, parity_y, seed, mode):
        if start != "envelope":
            return _seed(problem, start, parity_y, seed, mode)
        from solvers.fem.linalg import SPDSolver
        qp = WS.planar_state(problem, SPDSolver())
        x, y = problem.x_nodes, problem.y_nodes
        f = WrinkledField(x, y, problem.raw(qp), problem.nu)
        X, Y = np.meshgrid(x, y, indexing="ij")
        syy = f.stress(X.ravel(), Y.ravel())[1].reshape(X.shape)
        a = np.maximum(0.0, -syy) ** POW
        ax = np.gradient(a, x, axis=0); ay = np.gradient(a, y, axis=1); axy = np.gradient(ax, y, axis=1)
        ph = 0.0 if parity_y == 1 else -np.pi / 2
        w = np.cos(2*np.pi*K*Y + ph); wy = -2*np.pi*K*np.sin(2*np.pi*K*Y + ph)
        C = np.zeros((2*x.size, 2*y.size))
        C[0::2, 0::2] = a*w; C[1::2, 0::2] = ax*w; C[0::2, 1::2] = ay*w + a*wy; C[1::2, 1::2] = axy*w + ax*wy
        cz = WS._project_zeta(problem, C)
        A0 = math.sqrt(problem.nu * problem.T) / (2*np.pi*K)
        return cz * A0 / WS._max_abs(problem, cz), f"envelope k={K}"
    W.class_solve.seed_zeta = seed_zeta  # read where it is called
    lev = int(sys.argv[1]); py = int(sys.argv[2])
    scene = Scene.from_thickness(float(os.environ.get("TW", "4e-5")), T=0.01, nu=0.4, state='wrinkled', L=float(os.environ.get("LT", "8")), start="default")
    object.__setattr__(scene, "start", "envelope")
    mesh = W.wrinkle_nodes(scene.L, Resolution('ci', lev))
    t0 = time.perf_counter()
    cs = W.solve_class(scene, [mesh], py)
    fld = WrinkledField(mesh[0], mesh[1], cs.raw, scene.nu)
    lam, n = wrinkle_count(*fld.center_profile())
    h = cs.result.history
    print(f"K={K} POW={POW} lev={lev} py={py} its={cs.result.iterations} mu>0={sum(1 for r in h if r['mu']>0)} conv={cs.result.converged} wall={time.perf_counter()-t0:.1f} U={cs.energy:.13e} U0-Ufin={h[0]['U']-cs.energy:.3e} gain={cs.planar_energy-cs.energy:.4e} lam={lam:.4f} n={n}", flush=True)
