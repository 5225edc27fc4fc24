"""Benchmark (not a test): do fem and dmesh agree on the wrinkled state where both resolve it?

    python benchmarks/bench_wrinkled_cross.py [--results results/cross] [--L 4] [--eps-ratios 0.1 0.2 0.4]
                                              [--fem-levels -1 0 1] [--dmesh-levels 0 1 2]

Scenes: L̃ (default 4: on a shorter sheet λ is longer, so dmesh, which needs 20 rows per period for 1 %,
resolves it at ci +2), T̃ = 0.01, ν = 0.4, clamped, load control, ε = r·1e-6 for each r; both solvers at
that T̃ (the agreement rule of the wrinkled claims: no small-strain twin, see ``repro.run.needs_twin``).
The solves go through the harness (``execute.run_jobs``: the same observables, rows and resolution
honesty as the claims) into their own store (``<results>/ci``: reruns reuse what is stored), and the
table is ``studies.wrinkled_cross_check``: per solver the finest level ± its GCI error, and the
agreement (``verdict.agree``).  Prints Markdown (the table, then every row's level, 2λ/h, status and
wall time).
"""

from __future__ import annotations

import argparse

from repro.execute import run_jobs, versions
from repro.plan import Job
from repro.report import _md_table
from repro.results import Store
from repro.studies import wrinkled_cross_check
from solvers.api import Resolution, Scene


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--results", default="results/cross")
    ap.add_argument("--L", type=float, default=4.0)
    ap.add_argument("--eps-ratios", type=float, nargs="+", default=[0.1, 0.2, 0.4])
    ap.add_argument("--fem-levels", type=int, nargs="+", default=[-1, 0, 1])
    ap.add_argument("--dmesh-levels", type=int, nargs="+", default=[0, 1, 2])
    args = ap.parse_args()
    scenes = [Scene(state="wrinkled", eps=r * 1e-6, T=0.01, nu=0.4, L=args.L) for r in args.eps_ratios]
    jobs = [Job(s, sc, Resolution("ci", lv)) for s, levels in (("fem", args.fem_levels),
                                                               ("dmesh", args.dmesh_levels))
            for lv in levels for sc in scenes]
    store = Store(f"{args.results}/ci")
    run_jobs(store, sorted(jobs, key=lambda j: j.resolution.level), 1, False, versions(["fem", "dmesh"]))
    obs = store.observations()
    obs = obs[(obs.state == "wrinkled") & (abs(obs.L - args.L) < 1e-12)]
    print(_md_table(wrinkled_cross_check(obs)))
    print()
    cols = ["solver", "eps", "level", "status", "rows_per_wavelength", "wrinkle_wavelength", "converged",
            "wall_time"]
    print(_md_table(obs[[c for c in cols if c in obs]].sort_values(["solver", "eps", "level"])))


if __name__ == "__main__":
    main()
