"""Stiff and extreme scenes, each with its expected behaviour written down, run with bounded time.

Every extreme scene is solved in a child process with a wall-clock limit; the outcome per solver is one
of: ``ok`` (converged, and its expectation checked and met), ``wrong`` (converged but the expectation is
violated — reported, never hidden), ``not converged`` (the solver said so), ``error`` (a clear exception,
its message kept), ``timeout`` (killed at the limit), ``skipped`` (state not implemented).  A NaN in an
observable the expectation reads is ``wrong``, never ``ok``.
"""

from __future__ import annotations

import math
import multiprocessing as mp
import os
import signal
import sys
import time
from dataclasses import dataclass
from typing import Any, Callable

import pandas as pd

from repro.job_process import exit_with_parent, single_threaded_children
from solvers import SOLVER_NAMES, get_solver
from solvers.api import Resolution, Scene

__all__ = ["Extreme", "EXTREMES", "check_timeout", "exit_with_parent", "keep_stored", "run_extreme",
           "run_extremes", "select_extremes"]

_P = Scene(state="planar")
_B = Scene(state="buckling")
_F = Scene(state="tension_field")


@dataclass(frozen=True)
class Extreme:
    """One extreme scene: what it stresses, what we expect, and the check of that expectation."""

    id: str
    scene: Scene
    level: int
    expectation: str
    check: Callable[[dict[str, float]], bool] | None = None


def uniaxial_contraction(T: float, nu: float, small_strain: bool, Y: float = 1.0) -> float:
    """Transverse contraction Δ̃ of a uniform strip under the nominal tension T̃ (Saint-Venant limit).

    Small strain: Δ̃ = ν T̃/Y.  Green–Lagrange (St Venant–Kirchhoff membrane, dmesh's energy): S_yy = 0 gives
    E_yy = −ν E_xx and S_xx = Y E_xx; the nominal stress λ_x S_xx = T with λ_x = √(1 + 2E_xx) fixes E_xx,
    and Δ̃ = 1 − λ_y = 1 − √(1 − 2ν E_xx).
    """
    if small_strain:
        return nu * T / Y
    from scipy.optimize import brentq

    e_xx = brentq(lambda e: Y * e * math.sqrt(1.0 + 2.0 * e) - T, 0.0, T / Y)
    return 1.0 - math.sqrt(1.0 - 2.0 * nu * e_xx)


def _saint_venant(o: dict) -> bool:
    """Δ̃(0) equals the uniform strip's contraction of the solver's own kinematics within 0.1 %."""
    ref = uniaxial_contraction(o["T"], o["nu"], bool(o["small_strain"]))
    return abs(o["delta_center"] - ref) <= 1e-3 * ref


def _close(name: str, ref: float, rel: float) -> Callable[[dict], bool]:
    return lambda o: abs(o[name] - ref) <= rel * abs(ref)


EXTREMES: tuple[Extreme, ...] = (
    Extreme("planar_T_tiny", _P.replace(T=1e-6), 0,
            "T̃ = 1e-6: the linear limit; σ_yy/T as at T̃ = 0.01 for fem (exactly linear), "
            "and converged for dmesh",
            lambda o: math.isfinite(o["peak_compression_mid"]) and o["peak_compression_mid"] > 0),
    Extreme("planar_T_large", _P.replace(T=0.3), 0,
            "T̃ = 0.3: far outside the small-strain regime; fem is unchanged in σ/T, dmesh (Green–Lagrange) "
            "converges or fails clearly; the departure of its σ_yy/T peak is reported",
            lambda o: math.isfinite(o["peak_compression_mid"])),
    Extreme("planar_nu_zero", _P.replace(nu=0.0), 0,
            "ν = 0: no Poisson contraction, so the clamps induce no transverse stress: max|σ_yy|/T ≤ 1e-6",
            lambda o: abs(o["peak_compression_mid"]) <= 1e-6 and abs(o["delta_center"]) <= 1e-9),
    Extreme("planar_nu_incompressible", _P.replace(nu=0.499), 0,
            "ν = 0.499: nearly incompressible in plane stress (not singular: Y/(1−ν²) stays finite); "
            "converges, Δ̃(0) = νT̃ within 1 %",
            lambda o: abs(o["delta_center_over_nuT"] - 1) <= 0.01),
    Extreme("planar_square", _P.replace(L=1.0), 0,
            "L̃ = 1: the two clamp zones overlap; converges, no Poisson bulk (Δ̃(0) < νT̃)",
            lambda o: o["delta_center_over_nuT"] < 1.0),
    Extreme("planar_long", _P.replace(L=32.0), 0,
            "L̃ = 32: long sheet; converges, Δ̃(0) within 0.1 % of the uniform strip's (Saint-Venant): νT̃ in "
            "small strain, 1 − √(1 − 2νE_xx) for the Green–Lagrange sheet (``uniaxial_contraction``)",
            _saint_venant),
    Extreme("planar_very_coarse", _P, -5,
            "very coarse mesh (~10 triangles): a result or a clear error, no NaN",
            lambda o: math.isfinite(o["U"])),
    Extreme("planar_fine", _P, 2, "fine mesh (16× the ci tier): converges",
            lambda o: math.isfinite(o["peak_compression_mid"])),
    Extreme("buckling_nu_incompressible", _B.replace(nu=0.499), 0,
            "ν = 0.499: a certified threshold ε_c > 0", lambda o: o["eps_c"] > 0),
    Extreme("buckling_square", _B.replace(L=1.0), 0,
            "L̃ = 1: short sheet, a certified threshold ε_c > 0 (smaller compressed zone)",
            lambda o: o["eps_c"] > 0),
    Extreme("buckling_long", _B.replace(L=32.0), -1,
            "L̃ = 32 on a coarse mesh: a certified threshold ε_c > 0 (its value is in the claims' ε_c(L̃))",
            lambda o: o["eps_c"] > 0),
    Extreme("buckling_thin", _B.replace(T=1e-6), 0,
            "T̃ = 1e-6 (t/W ≈ 1e-7 at ε = ε_c): the threshold in ε does not depend on T̃",
            lambda o: o["eps_c"] > 0),
    # NOTE: tension-field extremes run at the bottom of the claim ladder (level −2; with dmesh's LADDER_SHIFT
    # its level 0, where a solve takes seconds at T̃ = 0.01 but ≈ 8× longer at small T̃)
    Extreme("tft_T_tiny", _F.replace(T=1e-6), -2,
            "T̃ = 1e-6: converges; compression-free (min σ₂/T ≥ −1e-3)",
            lambda o: o["min_principal_over_T"] >= -1e-3),
    Extreme("tft_T_large", _F.replace(T=0.3), -2,
            "T̃ = 0.3: converges or fails clearly; compression-free",
            lambda o: o["min_principal_over_T"] >= -1e-3),
    Extreme("tft_nu_zero", _F.replace(nu=0.0), -2,
            "ν = 0: no compression to relax: the TFT state is the planar one (σ_yy ≡ 0, Δ̃ = 0)",
            lambda o: abs(o["peak_compression_mid"]) <= 1e-6 and abs(o["delta_center"]) <= 1e-9),
    Extreme("tft_long", _F.replace(L=32.0), -3, "L̃ = 32: converges, compression-free",
            lambda o: o["min_principal_over_T"] >= -1e-3),
    Extreme("wrinkled_eps_1e-4", Scene(state="wrinkled", eps=1e-4), 0,
            "ε = 1e-4 ≫ ε_c: the planar state is stable; the wrinkled solve must return it (no wrinkles)"),
    Extreme("wrinkled_eps_1e-12", Scene(state="wrinkled", eps=1e-12), 0,
            "ε = 1e-12: wrinkles below mesh scale; a converged TFT-like state "
            "or a clear under-resolution error"),
)


def _solve_in_child(q: Any, solver: str, scene: Scene, res: Resolution, parent: int | None = None) -> None:
    # Ctrl-C reaches the whole process group: the parent handles it (kills this child and reports one
    # line), so the child must not die printing a traceback of its own
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    if parent is not None:
        exit_with_parent(parent)
    from repro.states import observe

    try:
        sol = get_solver(solver).solve(scene, res)
        obs, _ = observe(sol)  # a buckling solution carries its planar prestress
        q.put(("done", bool(sol.meta.converged), sol.meta.message, obs, sol.meta.wall_time))
    except Exception as exc:  # noqa: BLE001 — reported as a clear failure
        q.put(("error", False, f"{type(exc).__name__}: {exc}"[:300], {}, 0.0))


#: The children of ``run_extreme`` now solving (``_run_concurrently`` kills them on an interrupt).
_RUNNING: set[Any] = set()


def check_timeout(timeout: float | None) -> None:
    """A time limit is > 0 and finite seconds, or None (no limit); anything else is a ValueError."""
    if timeout is not None and not (isinstance(timeout, (int, float)) and math.isfinite(timeout)
                                    and timeout > 0):
        raise ValueError(f"timeout must be > 0 seconds (finite) or None for no limit, got {timeout!r}")


def run_extreme(ex: Extreme, solver: str, tier: str = "ci", timeout: float | None = 120.0,
                start_method: str = "spawn") -> dict[str, Any]:
    """Outcome of one extreme scene for one solver (a child process, killed after ``timeout`` s;
    ``None``: no limit).

    ``start_method``: how the child starts (``multiprocessing``); "fork" only where the parent has run
    no threaded solve (see the NOTE below) — the tests use it to see their monkeypatched solvers.
    """
    check_timeout(timeout)
    # the solver's LADDER_SHIFT for the state applies here too (dmesh's zero-bending sheet cannot fold
    # below ci −1, so a coarser "extreme" would only test that)
    level = ex.level + get_solver(solver).ladder_shift.get(ex.scene.state, 0)
    row: dict[str, Any] = {"extreme": ex.id, "solver": solver, "state": ex.scene.state, "level": level,
                           "expectation": ex.expectation}
    if ex.scene.state not in get_solver(solver).states:
        return {**row, "outcome": "skipped", "detail": f"not runnable yet: needs {ex.scene.state}",
                "wall_time": 0.0}
    # NOTE: "spawn" by default, not "fork": a child forked after the parent ran a threaded solve (GNU
    # OpenMP, as CHOLMOD uses, is not fork-safe) deadlocks in its first parallel call (measured: a 0.9 s
    # dmesh tension-field scene hung until killed after a dmesh solve in the parent).  A fresh
    # interpreter costs ≈ 1 s per scene.
    ctx = mp.get_context(start_method)
    q = ctx.Queue()
    p = ctx.Process(target=_solve_in_child, args=(q, solver, ex.scene, Resolution(tier, level), os.getpid()))
    t0 = time.perf_counter()
    p.start()
    _RUNNING.add(p)
    try:
        p.join(timeout)
    finally:  # also on Ctrl-C: no child outlives its parent's wait
        _RUNNING.discard(p)
        if p.is_alive():
            p.kill()
            p.join()
            killed = True
        else:
            killed = False
    wall = time.perf_counter() - t0
    if killed:
        return {**row, "outcome": "timeout", "detail": f"killed after {timeout:g} s", "wall_time": wall}
    if q.empty():
        return {**row, "outcome": "error",
                "detail": f"child exited with code {p.exitcode} (crash or out of memory)",
                "wall_time": wall}
    status, converged, msg, obs, _ = q.get()
    # what a check may need besides the observables: the scene and the solver's kinematics
    obs = {**obs, "T": ex.scene.T, "nu": ex.scene.nu, "small_strain": float(get_solver(solver).small_strain)}
    if status == "error":
        return {**row, "outcome": "error", "detail": msg, "wall_time": wall}
    if not converged:
        return {**row, "outcome": "not converged", "detail": msg, "wall_time": wall}
    keys = ("peak_compression_mid", "delta_center_over_nuT", "eps_c", "min_principal_over_T", "U")
    summary = ", ".join(f"{k}={obs[k]:.4g}" for k in keys if k in obs)
    try:
        ok = ex.check is None or bool(ex.check(obs))
    except (KeyError, TypeError) as exc:
        return {**row, "outcome": "wrong", "detail": f"observable missing: {exc}; {summary}",
                "wall_time": wall}
    return {**row, "outcome": "ok" if ok else "wrong", "detail": summary, "wall_time": wall}


def select_extremes(solvers: tuple[str, ...] = SOLVER_NAMES,
                    only: str | None = None) -> list[tuple[Extreme, str]]:
    """(extreme, solver) pairs whose name ``<solver>-<extreme id>`` matches the -k expression ``only``."""
    from repro.kexpr import matches

    return [(ex, s) for ex in EXTREMES for s in solvers
            if ex.scene.state in get_solver(s).states and (not only or matches(only, f"{s}-{ex.id}"))]


#: How much an outcome says about its scene: a timeout (killed at the limit) says nothing, a finished
#: solve something; of those only ``ok`` met its expectation.
_OUTCOME_RANK = {"timeout": 0, "skipped": 0, "error": 1, "not converged": 1, "wrong": 1, "ok": 2}


def keep_stored(old: dict[str, Any], new: dict[str, Any]) -> bool:
    """True when the stored row ``old`` must stay instead of ``new`` (same extreme and solver): a worse
    outcome (``_OUTCOME_RANK``: e.g. ``timeout`` from a limit too short for the scene) never replaces a
    better one of the same code version.  A new code version always replaces it."""
    if str(old.get("code_version")) != str(new.get("code_version")):
        return False
    rank = _OUTCOME_RANK.get(str(new.get("outcome")), 0)
    return rank < _OUTCOME_RANK.get(str(old.get("outcome")), 0)


def run_extremes(tier: str = "ci", solvers: tuple[str, ...] = SOLVER_NAMES, timeout: float | None = 120.0,
                 only: str | None = None, store: Any = None, quiet: bool = True,
                 jobs: int = 1) -> pd.DataFrame:
    """Run the extreme scenes; ``only``: a pytest-style -k expression on ``<solver>-<extreme id>``.

    Each row records its tier and the solver's code version; with a ``store`` (``repro.results.Store``)
    each is merged into its ``extremes`` table as soon as it finishes, keyed by (extreme, solver), so an
    interrupted run keeps what finished and other rows are never dropped; a worse outcome never
    replaces a better stored one of the same code version (``keep_stored``: the stored row is kept, and
    returned, its detail saying what this run saw).

    ``jobs``: how many children solve at once (each its own scene and time limit; with ``jobs`` > 1 each
    gets one BLAS/OpenMP thread, ``repro.job_process.single_threaded_children``).  Rows are stored as they
    finish and returned in ``select_extremes`` order, whatever the order of finishing.
    """
    from repro.results import EXTREME_KEYS
    from repro.versions import code_versions

    check_timeout(timeout)
    if not (isinstance(jobs, int) and jobs >= 1):
        raise ValueError(f"jobs must be an integer >= 1, got {jobs!r}")
    pairs = select_extremes(solvers, only)
    version = code_versions(dict.fromkeys(s for _, s in pairs))
    rows: dict[int, dict[str, Any]] = {}

    def finish(i: int, row: dict[str, Any]) -> None:
        ex, s = pairs[i]
        row = {**row, "tier": tier, "code_version": version[s]}
        kept, seen_outcome, seen_wall = "", row["outcome"], row["wall_time"]
        if store is not None:
            merged = store.upsert("extremes", pd.DataFrame([row]), EXTREME_KEYS, keep_old=keep_stored)
            old = merged[(merged.extreme == ex.id) & (merged.solver == s)]
            if not old.empty and keep_stored(old.iloc[-1].to_dict(), row):
                seen = f"this run: {row['outcome']}, {row['detail']}"
                kept = f"; stored {old.iloc[-1]['outcome']} of the same code kept"
                row = {**old.iloc[-1].to_dict(), "detail": f"{old.iloc[-1]['detail']} ({seen})"}
        rows[i] = row
        if not quiet:
            print(f"[{len(rows):3d}/{len(pairs)}] {s:5s} {ex.id:28s} {seen_outcome} "
                  f"({seen_wall:.1f} s){kept}", file=sys.stderr, flush=True)

    if jobs == 1 or len(pairs) < 2:
        for i, (ex, s) in enumerate(pairs):
            finish(i, run_extreme(ex, s, tier, timeout))
    else:
        _run_concurrently(pairs, tier, timeout, jobs, finish)
    return pd.DataFrame([rows[i] for i in sorted(rows)])


def _run_concurrently(pairs: list[tuple[Extreme, str]], tier: str, timeout: float | None, jobs: int,
                      finish: Callable[[int, dict[str, Any]], None]) -> None:
    """``run_extreme`` of every pair, ``jobs`` at a time: each waits for its child in a thread of its own,
    and ``finish`` runs here, in the calling thread, as each one ends.  On an interrupt (Ctrl-C, or an
    error in ``finish``) every running child is killed before the exception goes on; what finished stays
    finished, and a scene cut short is not stored."""
    from concurrent.futures import FIRST_COMPLETED, ThreadPoolExecutor, wait

    with single_threaded_children(), ThreadPoolExecutor(max_workers=jobs) as pool:
        todo = {pool.submit(run_extreme, ex, s, tier, timeout): i for i, (ex, s) in enumerate(pairs)}
        try:
            while todo:
                done, _ = wait(todo, timeout=0.5, return_when=FIRST_COMPLETED)
                for f in sorted(done, key=todo.__getitem__):  # those done together: in order
                    finish(todo.pop(f), f.result())
        except BaseException:
            for f in todo:
                f.cancel()
            while not all(f.done() for f in todo):  # a child started after a kill is killed next round
                for p in _RUNNING.copy():  # copied under the GIL: the threads add and discard
                    p.kill()
                wait(todo, timeout=0.1)
            raise
