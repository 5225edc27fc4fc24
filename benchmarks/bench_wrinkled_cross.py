"""Benchmark (not a test): do fem and dmesh agree on the wrinkled state where both resolve it?

    python benchmarks/bench_wrinkled_cross.py [--results results/cross] [--L 4] [--eps-ratios 0.1 0.2 0.4]
                                              [--fem-levels -1 0 1] [--dmesh-levels 0 1 2]
                                              [--no-tft] [--matched] [--small-strain]

Scenes: L̃ (default 4: on a shorter sheet λ is longer, so dmesh, which needs 20 rows per period for 1 %,
resolves it at ci +2), T̃ = 0.01, ν = 0.4, clamped, load control, ε = r·1e-6 for each r; both solvers at
that T̃ by default (both models as they are; ``--small-strain`` for the agreement rule of the claims,
``repro.run.needs_twin``).
The solves go through the harness (``execute.run_jobs``: the same observables, rows and resolution
honesty as the claims) into their own store (``<results>/ci``: reruns reuse what is stored), and the
table is ``studies.wrinkled_cross_check``: per solver the finest level ± its GCI error, and the
agreement (``verdict.agree``).  The tension-field state of (L̃, T̃) is solved on the same levels, so
that U − U_TFT is compared too (each solver's own TFT row of the same level; ``--no-tft`` leaves it out).
``--matched`` also solves the threshold on the same levels and fem at ε·ε_c^fem/ε_c^dmesh (finest
levels), and prints a second table that pairs dmesh at ε with fem at the same ε/ε_c of its own model.
``--small-strain`` solves dmesh (Green–Lagrange) at T̃·``SMALL_STRAIN_FACTOR`` instead and restates its
rows at T̃ by FvK homogeneity (``studies.as_small_strain_twin``): the agreement rule of the other claims,
its small-strain limit against fem (FvK), so that the models coincide and only the numerics are compared.
Prints Markdown (the tables, then every row's level, 2λ/h, status and wall time).
"""

from __future__ import annotations

import argparse

import pandas as pd

from repro.execute import run_jobs
from repro.plan import SMALL_STRAIN_FACTOR, Job
from repro.report import _md_table
from repro.results import Store
from repro.studies import as_small_strain_twin, wrinkled_cross_check
from repro.versions import code_versions
from solvers.api import Resolution, Scene


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--results", default="results/cross")
    ap.add_argument("--L", type=float, default=4.0)
    ap.add_argument("--eps-ratios", type=float, nargs="+", default=[0.1, 0.2, 0.4])
    ap.add_argument("--fem-levels", type=int, nargs="+", default=[-1, 0, 1])
    ap.add_argument("--dmesh-levels", type=int, nargs="+", default=[0, 1, 2])
    ap.add_argument("--no-tft", action="store_true", help="leave out the tension-field solves (U − U_TFT)")
    ap.add_argument("--matched", action="store_true", help="also compare at equal ε/ε_c (see docstring)")
    ap.add_argument("--small-strain", action="store_true",
                    help="dmesh at T̃·SMALL_STRAIN_FACTOR, restated at T̃ (see docstring)")
    args = ap.parse_args()
    levels = {"fem": args.fem_levels, "dmesh": args.dmesh_levels}
    T = 0.01
    base = Scene(T=T, nu=0.4, L=args.L)
    scenes = [base.replace(state="wrinkled", eps=r * 1e-6) for r in args.eps_ratios]
    extra = ([] if args.no_tft else [base.replace(state="tension_field")])
    extra += [base.replace(state="buckling")] if args.matched else []
    store = Store(f"{args.results}/ci")
    twin = {"dmesh": SMALL_STRAIN_FACTOR} if args.small_strain else {}

    def solve(by_solver: dict[str, list[Scene]]) -> pd.DataFrame:
        """Solve (or reuse) the scenes, each solver at its T̃ (dmesh's twin at T̃·factor), and return the
        rows at T̃ (the twin's restated)."""
        jobs = [Job(s, sc.replace(T=sc.T * twin.get(s, 1.0)), Resolution("ci", lv))
                for s, scs in by_solver.items() for lv in levels[s] for sc in scs]
        run_jobs(store, sorted(jobs, key=lambda j: j.resolution.level), 1, False, code_versions(list(levels)))
        obs = store.observations()
        obs = obs[abs(obs.L - args.L) < 1e-12]
        parts = [obs[(obs.solver == s) & (abs(obs["T"] - T) < 1e-12 * T)] for s in levels if s not in twin]
        parts += [as_small_strain_twin(obs[obs.solver == s], T, f) for s, f in twin.items()]
        return pd.concat(parts, ignore_index=True)

    obs = solve({s: scenes + extra for s in levels})
    if twin:
        print(f"dmesh: its small-strain twin, solved at T̃ = {T * SMALL_STRAIN_FACTOR:g} and restated at "
              f"T̃ = {T:g} (λ, σ/T̃ as they are; A × √(T̃/T̃′), energies × (T̃/T̃′)²)\n")
    shown = obs[obs.eps.isin([sc.eps for sc in scenes]) | (obs.state != "wrinkled")]
    print(_md_table(wrinkled_cross_check(shown)))
    print()
    if args.matched:
        print(matched_table(obs, scenes, solve))
        print()
    cols = ["solver", "state", "eps", "T_solved", "level", "status", "rows_per_wavelength",
            "wrinkle_wavelength", "U", "eps_c", "converged", "wall_time"]
    print(_md_table(obs[[c for c in cols if c in obs]].sort_values(["solver", "state", "eps", "level"])))


def matched_table(obs: pd.DataFrame, scenes: list[Scene], solve) -> str:
    """fem at ε·ε_c^fem/ε_c^dmesh against dmesh at ε: the cross-check at equal distance to each model's
    own threshold (ε_c of the finest buckling level of each solver)."""
    bk = obs[(obs.state == "buckling") & (obs.status == "ok")].sort_values("level")
    eps_c = {s: float(bk[bk.solver == s].eps_c.iloc[-1]) for s in ("fem", "dmesh")}
    factor = eps_c["fem"] / eps_c["dmesh"]
    matched = {sc.eps: sc.replace(eps=sc.eps * factor) for sc in scenes}
    obs = solve({"fem": list(matched.values())})
    fem = obs[(obs.solver == "fem") & (obs.state == "wrinkled")
              & obs.eps.isin([m.eps for m in matched.values()])].copy()
    fem["eps"] = fem.eps.map({m.eps: e for e, m in matched.items()})  # paired with dmesh's ε
    rest = obs[~((obs.solver == "fem") & (obs.state == "wrinkled"))]
    rest = rest[(rest.state != "wrinkled") | rest.eps.isin(list(matched))]
    table = wrinkled_cross_check(pd.concat([fem, rest], ignore_index=True))
    return (f"At equal ε/ε_c: ε_c = {eps_c['fem']:.5g} (fem), {eps_c['dmesh']:.5g} (dmesh); fem solved at "
            f"ε × {factor:.5f} (the scene column names dmesh's ε)\n\n" + _md_table(table))


if __name__ == "__main__":
    main()
