"""One class solve per named start (e.g. sine4 … sine12: sinusoidal starts with k periods).

The ad hoc script `starts.py` of benchmarks/RESULTS_wrinkled_fem.md §9 (session of 2026-12-18; entered in
commits 3d3a29e and 19ea822), moved here verbatim (only put under a ``__main__`` guard, so that importing
it runs nothing).  Run from the repository root:

    python benchmarks/wrinkled_fem_sine_starts.py LEVEL Y_PARITY T/W L START [START ...]
        # §9: -1 1 4e-5 8 sine4 sine6 sine8 sine9 sine10 sine12

NOTE: it drives (and some variants monkeypatch) the fem wrinkled solver's internals as they were in
that session; names or signatures may have moved since — check them against the commit above
(`git worktree add /tmp/wt <commit>`) before rerunning.  Heavy: minutes per solve on 2 cores.
"""
# ruff: noqa: E401, E501, E702 -- kept verbatim (an ad hoc script's style)
import sys, time
from solvers.api import Resolution, Scene
from solvers.fem import wrinkled as W
from solvers.fem.wrinkled.field import WrinkledField, wrinkle_count

if __name__ == "__main__":
    lev = int(sys.argv[1]); py = int(sys.argv[2]); tw = float(sys.argv[3]); L = float(sys.argv[4])
    for start in sys.argv[5:]:
        scene = Scene.from_thickness(tw, T=0.01, nu=0.4, state='wrinkled', L=L, start=start)
        mesh = W.wrinkle_nodes(scene.L, Resolution('ci', lev))
        t0 = time.perf_counter()
        cs = W.solve_class(scene, [mesh], py)
        f = WrinkledField(mesh[0], mesh[1], cs.raw, scene.nu)
        lam, n = wrinkle_count(*f.center_profile())
        nmu = sum(1 for h in cs.result.history if h['mu'] > 0)
        print(f"{start:10s} py={py} its={cs.result.iterations:3d} (mu>0 {nmu:3d}) wall={time.perf_counter()-t0:6.1f} conv={cs.result.converged} U={cs.energy:.13e} gain={cs.planar_energy-cs.energy:.5e} lam={lam:.4f} n={n}", flush=True)
