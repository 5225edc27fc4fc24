"""Error against run time for every solver × state × headline observable (issue: work–precision).

Each solver solves the default scene of each state (``repro.states``: ``StateSpec.default_scene``) on the
state's refinement ladder (``bench_levels``, mesh size halving per level) and reports its headline
observables (``headline``); the reference is the Richardson extrapolation of the three finest levels
(``repro.fit.richardson``, with the observed order and grid convergence index), and the error of a level is
|v − v_ref| / |v_ref|.  The finest levels are judged against a reference built from themselves, so their
errors are estimates, not measurements; the table says so.  Solves are stored in the tier's results like
any other, so claims and work–precision never solve the same scene twice.

The wrinkled state's ladder is that of ``repro.fit.ladder_error``: where a coarser level does not resolve
λ (2λ/h below the solver's rows needed) no order is measured and the reference is the finest level itself
(``reference_kind`` "finest"); where the finest level does not resolve it, no error is measurable at all
(``reference_kind`` "none", ``rel_error`` NaN).  U − U_TFT pairs each wrinkled level with the
tension-field row of the same level (``repro.studies.with_energy_over_tft``); its wall time is the sum of
the two solves, and it is converged only where both are.
"""

from __future__ import annotations

import math
from typing import Callable

import pandas as pd

from repro.execute import UNDER_RESOLVED, run_jobs
from repro.fit import ladder_error, richardson
from repro.kexpr import matches
from repro.plan import Job
from repro.results import Store
from repro.states import STATES, TENSION_FIELD, StateSpec, reference_scene
from repro.studies import time_to, with_energy_over_tft
from repro.versions import code_versions
from solvers import SOLVER_NAMES, get_solver
from solvers.api import Resolution

__all__ = ["HEADLINE", "LEVELS", "DERIVED", "REFERENCE_KINDS", "series", "work_precision", "time_to"]

#: Headline observables and refinement ladder per state (``StateSpec.headline``/``bench_levels``).
HEADLINE: dict[str, tuple[str, ...]] = {s.name: s.headline for s in STATES.values()}
LEVELS: dict[str, tuple[int, ...]] = {s.name: s.bench_levels for s in STATES.values()}

#: The derived headline columns (``StateSpec.derived``): the state whose rows of the same solver and level
#: they pair with, and the function that adds the column to the state's rows of an observation table.
DERIVED: dict[str, tuple[str, Callable[[pd.DataFrame], pd.DataFrame]]] = {
    "U_minus_tft": (TENSION_FIELD.name, with_energy_over_tft),
}

#: ``reference_kind`` of a work–precision row: "richardson" (three resolved levels, order measured when
#: monotone), "finest" (a coarser level under-resolved: no order, the reference is the finest value),
#: "none" (the finest level under-resolved: no error measurable).
REFERENCE_KINDS = ("richardson", "finest", "none")


def series(solvers: tuple[str, ...] = SOLVER_NAMES, only: str | None = None) -> list[tuple[str, str]]:
    """(solver, state) pairs to measure: states the solver implements whose name ``<solver>-<state>``
    matches the -k expression ``only``."""
    return [(name, st) for name in solvers for st in HEADLINE
            if st in get_solver(name).states and (not only or matches(only, f"{name}-{st}"))]


def _jobs(name: str, st: StateSpec, tier: str, levels: tuple[int, ...]) -> list[Job]:
    """The state's default-scene ladder, and the rows its derived columns pair with."""
    scene = st.default_scene(tier)
    jobs = [Job(name, scene, Resolution(tier, lv)) for lv in levels]
    for col in st.derived:
        ref = reference_scene(scene, DERIVED[col][0])
        jobs += [Job(name, ref, Resolution(tier, lv)) for lv in levels]
    return jobs


def _rows(store: Store, jobs: list[Job], version: str) -> pd.DataFrame:
    recs = [store.get(j.key(version)) for j in jobs]
    return pd.DataFrame([r for r in recs if r is not None and r.get("status") in ("ok", UNDER_RESOLVED)])


def _error(vals: list[float], status: list[str]) -> tuple[float, float, str]:
    """(reference, observed order, reference kind) of a ladder's three finest values."""
    if status[-1] == UNDER_RESOLVED:
        return math.nan, math.nan, "none"
    if UNDER_RESOLVED in status[:-1]:
        _, order, ref = ladder_error(vals, True)
        return ref, order, "finest"
    _, order, ref = richardson(vals)
    return ref, order, "richardson"


def _true(v: object) -> bool:
    """A stored flag (a bool, or its text after a CSV round trip) as a bool."""
    return str(v).strip().lower() in ("true", "1", "1.0")


def _series(solver: str, state: str, obs: str, table: pd.DataFrame, tier: str, version: str) -> list[dict]:
    """The rows of one solver × state × observable from the stored rows ``table`` of its ladder."""
    mine, cost, ref_ok = table[table.state == state], None, None
    if obs in DERIVED:  # its cost and convergence are those of both solves it needs
        paired = DERIVED[obs][1](table)
        mine = paired[paired[obs].notna()] if obs in paired else mine.iloc[0:0]
        ref_rows = table[table.state == DERIVED[obs][0]].set_index("level")
        cost = {int(lv): float(ref_rows.wall_time.get(lv, math.nan)) for lv in mine.level}
        ref_ok = {int(lv): _true(ref_rows.converged.get(lv, False)) for lv in mine.level}
    mine = mine.sort_values("level")
    vals = [float(v) for v in mine.get(obs, pd.Series(dtype=float))]
    if len(vals) < 3 or not all(math.isfinite(v) for v in vals[-3:]):
        return []
    ref, order, kind = _error(vals[-3:], list(mine.status)[-3:])
    out = []
    for (_, r), v in zip(mine.iterrows(), vals):
        rel = math.nan if kind == "none" else abs(v - ref) / abs(ref) if ref != 0 else abs(v - ref)
        out.append({"solver": solver, "state": state, "observable": obs, "level": int(r["level"]),
                    "n_triangles": int(r["n_triangles"]), "n_dofs": int(r["n_dofs"]),
                    "wall_time": float(r["wall_time"]) + (cost[int(r["level"])] if cost else 0.0),
                    "value": v, "reference": ref, "observed_order": order, "rel_error": rel,
                    "converged": _true(r["converged"]) and (ref_ok is None or ref_ok[int(r["level"])]),
                    "status": str(r["status"]), "reference_kind": kind,
                    "rows_per_wavelength": float(r.get("rows_per_wavelength", math.nan)),
                    "tier": tier, "code_version": version})
    return out


def work_precision(store: Store, tier: str = "ci", solvers: tuple[str, ...] = SOLVER_NAMES,
                   levels: dict[str, tuple[int, ...]] | None = None, quiet: bool = False,
                   only: str | None = None) -> pd.DataFrame:
    """The work–precision rows of the selected series (``only``: -k on ``<solver>-<state>``), each with
    its tier and the solver's code version; merge them into the store with ``Store.upsert``
    (keys ``repro.results.WORK_PRECISION_KEYS``)."""
    version = code_versions(solvers)
    levels = levels or LEVELS
    rows = []
    chosen = series(solvers, only)
    for name in solvers:
        states = [STATES[st] for s, st in chosen if s == name]
        if not states:
            continue
        jobs = {st.name: _jobs(name, st, tier, levels[st.name]) for st in states}
        todo = dict.fromkeys(j for js in jobs.values() for j in js)  # a tension-field row may pair twice
        run_jobs(store, list(todo), quiet=quiet, version=version)
        for st in states:
            table = _rows(store, jobs[st.name], version[name])
            for obs in st.headline if not table.empty else ():
                rows += _series(name, st.name, obs, table, tier, version[name])
    return pd.DataFrame(rows)
