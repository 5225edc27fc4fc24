"""Error against run time for every solver × state × headline observable (issue: work–precision).

Each solver solves the default scene of each state on a refinement ladder (mesh size halving per level);
the reference is the Richardson extrapolation of the three finest levels (``repro.fit.richardson``, with
the observed order and grid convergence index), and the error of a level is |v − v_ref| / |v_ref|.  The
finest levels are judged against a reference built from themselves, so their errors are estimates, not
measurements; the table says so.  Solves are stored in the tier's results like any other, so claims and
work–precision never solve the same scene twice.
"""

from __future__ import annotations

import math


import pandas as pd

from repro.fit import richardson
from repro.results import Store
from repro.run import Job, run_jobs, versions
from solvers import SOLVER_NAMES, get_solver
from solvers.api import Resolution, Scene

__all__ = ["HEADLINE", "LEVELS", "series", "work_precision", "time_to"]

HEADLINE: dict[str, tuple[str, ...]] = {
    "planar": ("x_star_mid", "x_max_mid", "peak_compression_mid", "U"),
    "buckling": ("eps_c", "mode_wavelength"),
    "tension_field": ("x_star_mid", "U", "delta_center", "min_principal_over_T"),
}
#: Refinement ladder per state on the chosen tier.  Tension field: ci+1 costs ≈ 70 s (fem) and ≈ 15 s
#: (dmesh); dmesh cannot fold below ci −1, so its −2 point measures the unfolded state's error.
LEVELS: dict[str, tuple[int, ...]] = {"planar": (-3, -2, -1, 0, 1), "buckling": (-2, -1, 0, 1),
                                      "tension_field": (-2, -1, 0, 1)}


def series(solvers: tuple[str, ...] = SOLVER_NAMES, only: str | None = None) -> list[tuple[str, str]]:
    """(solver, state) pairs to measure: states the solver implements whose name ``<solver>-<state>``
    matches the -k expression ``only``."""
    from repro.kexpr import matches

    return [(name, st) for name in solvers for st in HEADLINE
            if st in get_solver(name).states and (not only or matches(only, f"{name}-{st}"))]


def work_precision(store: Store, tier: str = "ci", solvers: tuple[str, ...] = SOLVER_NAMES,
                   levels: dict[str, tuple[int, ...]] | None = None, quiet: bool = False,
                   only: str | None = None) -> pd.DataFrame:
    """The work–precision rows of the selected series (``only``: -k on ``<solver>-<state>``), each with
    its tier and the solver's code version; merge them into the store with ``Store.upsert``
    (keys ``repro.results.WORK_PRECISION_KEYS``)."""
    version = versions(solvers)
    levels = levels or LEVELS
    rows = []
    chosen = series(solvers, only)
    for name in solvers:
        states = [st for s, st in chosen if s == name]
        if not states:
            continue
        jobs = []
        for st in states:
            for lv in levels[st]:
                jobs.append(Job(name, Scene(state=st), Resolution(tier, lv)))
        run_jobs(store, jobs, quiet=quiet, version=version)
        for st in states:
            recs = [store.get(Job(name, Scene(state=st), Resolution(tier, lv)).key(version[name]))
                    for lv in levels[st]]
            recs = [r for r in recs if r is not None and r.get("status") == "ok"]
            for obs in HEADLINE[st]:
                vals = [float(r.get(obs, math.nan)) for r in recs]
                if len(vals) < 3 or not all(math.isfinite(v) for v in vals[-3:]):
                    continue
                err_ref, order, ref = richardson(vals[-3:])
                for r, v in zip(recs, vals):
                    rel = abs(v - ref) / abs(ref) if ref != 0 else abs(v - ref)
                    rows.append({"solver": name, "state": st, "observable": obs, "level": int(r["level"]),
                                 "n_triangles": int(r["n_triangles"]), "n_dofs": int(r["n_dofs"]),
                                 "wall_time": float(r["wall_time"]), "value": v, "reference": ref,
                                 "observed_order": order, "rel_error": rel,
                                 "converged": bool(r["converged"]), "tier": tier,
                                 "code_version": version[name]})
    return pd.DataFrame(rows)


def time_to(df: pd.DataFrame, target: float) -> pd.DataFrame:
    """Per solver × state × observable: the least wall time whose relative error is ≤ ``target``."""
    out = []
    for (s, st, ob), g in df.groupby(["solver", "state", "observable"]):
        # an error of exactly 0 is the reference compared with itself (order not measurable): no evidence
        ok = g[(g.rel_error <= target) & (g.rel_error > 0)]
        finest = g.level.max()
        if ok.empty:
            out.append({"solver": s, "state": st, "observable": ob, f"time to {target:g}": "not reached"})
            continue
        best = ok.sort_values("wall_time").iloc[0]
        note = (" (finest levels: error estimated from the extrapolation itself)"
                if best.level >= finest - 1 else "")
        out.append({"solver": s, "state": st, "observable": ob,
                    f"time to {target:g}":
                        f"{best.wall_time:.2f} s at {int(best.n_triangles)} triangles{note}"})
    return pd.DataFrame(out)


