"""One `solve_wrinkled` and every branch it found: U, certified, n_negative, λ, half-waves, label.

The ad hoc script `esc.py` of benchmarks/RESULTS_wrinkled_fem.md §8 (session of 2026-12-15; entered in
commits b2e1143 and 4b4f740), moved here verbatim (only put under a ``__main__`` guard, so that importing
it runs nothing).  Run from the repository root:

    python benchmarks/wrinkled_fem_branches.py L EPS/1e-6 LEVEL     # §8: 8 0 0 (0: the t/W = 4e-5 scene)

NOTE: it drives (and some variants monkeypatch) the fem wrinkled solver's internals as they were in
that session; names or signatures may have moved since — check them against the commit above
(`git worktree add /tmp/wt <commit>`) before rerunning.  Heavy: minutes per solve on 2 cores.
"""
# ruff: noqa: E401, E501, E701, E702 -- kept verbatim (an ad hoc script's style)
import sys, time
from solvers.api import Resolution, Scene
from solvers.fem.wrinkled import solve_wrinkled

if __name__ == "__main__":
    L, r, lev = float(sys.argv[1]), float(sys.argv[2]), int(sys.argv[3])
    sc = Scene(state="wrinkled", eps=r * 1e-6, T=0.01, nu=0.4, L=L) if r > 0 else Scene.from_thickness(4e-5, T=0.01, nu=0.4, state='wrinkled', L=L)
    t0 = time.perf_counter(); sol = solve_wrinkled(sc, Resolution("ci", lev))
    print("wall", round(time.perf_counter() - t0, 1), sol.meta.converged, "U", repr(sol.energy))
    for b in sol.branches: print("  ", round(b.energy, 16), b.certified, b.n_negative, round(b.wavelength, 5), b.n_wrinkles, b.label[-70:])
    print({k: v for k, v in sol.diagnostics.items() if "iterations_y" in k or "wall_time_y" in k})
