"""The runner: claims → the scenes they need → solves (cached on disk) → claim verdicts.

Each scene is solved once per solver and resolution, whatever number of claims use it; finished
observations are stored as they complete, so an interrupted run resumes without losing them.  A solve
that raises, or does not converge, becomes an observation with that status, and every claim that needs
it is INCONCLUSIVE with the cause — the rest of the sweep goes on.

Discretization error: every scene is solved on the tier's resolution ladder ``LADDER`` (levels −2, −1, 0:
mesh densities ρ₀/16, ρ₀/4, ρ₀ of the tier, i.e. the mesh size halves at each step), shifted up for a
solver whose ``LADDER_SHIFT`` asks for it (one shift per claim: ``resolution_for``); each claim's value
is computed on each level, and the Richardson / grid-convergence-index estimate of the finest level's
error (``repro.fit.richardson``) is its discretization uncertainty.
"""

from __future__ import annotations

import math
import multiprocessing as mp
import sys
import time
import traceback
from concurrent.futures import ProcessPoolExecutor
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any, Callable, Iterable

import numpy as np
import pandas as pd

from repro import verdict as V
from repro.claims import CLAIMS, Claim, scenes_of
from repro.fit import FitRefused, fit_power_law, richardson
from repro.observables import observe
from repro.results import Store, code_version, row_key
from repro.scenes import SCENE_SETS
from solvers import SOLVER_NAMES, get_solver
from solvers.api import Resolution, Scene

__all__ = ["LADDER", "Job", "ClaimResult", "jobs_for", "solve_and_observe", "run_jobs", "evaluate",
           "apply_agreement", "evaluate_claim", "run", "select", "results_dir", "versions", "claim_scenes",
           "SMALL_STRAIN_FACTOR"]

LADDER = (-2, -1, 0)
_SCENE_COLUMNS = ("state", "L", "nu", "T", "eps", "loading", "clamp", "n_modes", "seed", "start")


def results_dir(tier: str, base: Path | str = "results") -> Path:
    return Path(base) / tier


@dataclass(frozen=True)
class Job:
    solver: str
    scene: Scene
    resolution: Resolution

    def key(self, version: str) -> str:
        return row_key(self.solver, self.scene.key(), self.resolution.key(), version)

    def label(self) -> str:
        sc = self.scene
        return (f"{self.solver:5s} {sc.state:13s} L={sc.L:g} nu={sc.nu:g} T={sc.T:g}"
                + (f" eps={sc.eps:.3g}" if sc.eps else "") + f" [{self.resolution.key()}]")


def resolution_for(solver: str, c: Claim, tier: str, level: int) -> Resolution:
    """The resolution a ladder level means for this solver and claim: its ``LADDER_SHIFT`` for the
    claim's states, the largest of them, applied to *every* scene of the claim.

    NOTE: one shift per claim, not per scene: a claim that compares two states (U_TFT against U_plane,
    x*_TFT / x*_plane) must compare them on the same mesh.
    """
    shifts = get_solver(solver).ladder_shift
    return Resolution(tier, level + max((shifts.get(st, 0) for st in c.needs), default=0))


def _ladder_text(solver: str, c: Claim, tier: str) -> str:
    """The ladder's levels for this solver and claim, e.g. "−1/0/+1 of ci" (each ×4 triangles)."""
    return "/".join(f"{resolution_for(solver, c, tier, lv).level:+d}" for lv in LADDER) + f" of {tier}"


def _planar_twin(scene: Scene) -> Scene:
    return scene.replace(state="planar", eps=0.0)


#: T̃ of the small-strain twin scenes is the claim's T̃ times this factor (see ``small_strain_twin``).
SMALL_STRAIN_FACTOR = 1e-4


def claim_scenes(c: Claim, set_name: str, scale_T: float = 1.0, whole: bool = False) -> tuple[Scene, ...]:
    """The scenes of one of a claim's scene sets, with T̃ scaled by ``scale_T`` (1: as registered);
    restricted to the claim's ``subset`` unless ``whole`` (the solves cover the whole set, for figures)."""
    scenes = scenes_of(c) if set_name == c.scenes and not whole else SCENE_SETS[set_name].scenes()
    return scenes if scale_T == 1.0 else tuple(sc.replace(T=sc.T * scale_T) for sc in scenes)


def jobs_for(claims: Iterable[Claim], solvers: Iterable[str], tier: str, scale_T: float = 1.0) -> list[Job]:
    """All (solver, scene, resolution) a set of claims needs, in a dependency-respecting order."""
    jobs: dict[tuple, Job] = {}

    def add(job: Job) -> None:
        if job.scene.state == "buckling":  # its observables need the planar compressed zones
            add(Job(job.solver, _planar_twin(job.scene), job.resolution))
        jobs.setdefault((job.solver, job.scene, job.resolution), job)

    for name in solvers:
        states = get_solver(name).states
        for c in claims:
            if name not in c.solvers or not set(c.needs) <= set(states):
                continue
            sets = [claim_scenes(c, n, scale_T, whole=True) for n in (c.scenes, c.reference) if n]
            for scenes in sets:
                for level in LADDER:
                    for sc in scenes:
                        add(Job(name, sc, resolution_for(name, c, tier, level)))
    # cheap first: coarse levels, then by state
    return sorted(jobs.values(), key=lambda j: (j.resolution.level, j.scene.state != "planar"))


def solve_and_observe(job: Job, planar_profile: dict | None = None) -> tuple[dict[str, Any], dict]:
    """Solve one job and compute its observables; failures become a row with status 'error'."""
    row: dict[str, Any] = {"solver": job.solver, "tier": job.resolution.tier, "level": job.resolution.level,
                           "n_triangles": job.resolution.n_triangles(job.scene.L)}
    row.update({k: getattr(job.scene, k) for k in _SCENE_COLUMNS})
    t0 = time.perf_counter()
    try:
        sol = get_solver(job.solver).solve(job.scene, job.resolution)
        m = sol.meta
        row.update(converged=bool(m.converged), iterations=int(m.iterations), residual=float(m.residual),
                   n_dofs=int(m.n_dofs), wall_time=float(m.wall_time), message=str(m.message))
        obs, prof = observe(sol, planar_profile)
        bad = [k for k, v in obs.items() if isinstance(v, float) and math.isnan(v)]
        row.update(obs)
        row["status"] = "ok"
        row["nan_observables"] = " ".join(bad)
        return row, prof
    except Exception as exc:  # noqa: BLE001 — any failure of one scene must not stop the sweep
        tb = traceback.format_exception_only(type(exc), exc)[-1].strip()
        row.update(status="error", converged=False, iterations=0, residual=math.nan, n_dofs=0,
                   wall_time=time.perf_counter() - t0, message=tb[:500])
        return row, {}


def _worker(args: tuple[Job, dict | None]) -> tuple[dict, dict]:
    return solve_and_observe(*args)


class _Progress:
    """One line per finished job on stderr, with elapsed time; silent when ``quiet``."""

    def __init__(self, total: int, quiet: bool = False) -> None:
        self.total, self.done, self.t0, self.quiet = total, 0, time.perf_counter(), quiet

    def __call__(self, job: Job, row: dict, cached: bool = False) -> None:
        self.done += 1
        if self.quiet:
            return
        what = "cached" if cached else f"{row.get('wall_time', 0):6.2f} s {row.get('status')}"
        if row.get("status") == "ok" and not row.get("converged"):
            what += " NOT CONVERGED"
        print(f"[{self.done:3d}/{self.total}] {time.perf_counter() - self.t0:7.1f} s  {job.label()}  {what}",
              file=sys.stderr, flush=True)


def versions(solvers: Iterable[str] = SOLVER_NAMES) -> dict[str, str]:
    """Code version per solver, computed once per run so that rows and lookups use the same one."""
    return {s: code_version(s) for s in solvers}


def run_jobs(store: Store, jobs: list[Job], n_workers: int = 1, quiet: bool = False,
             version: dict[str, str] | None = None) -> None:
    """Solve every job not already in ``store``; store each as soon as it finishes."""
    version = version or versions({j.solver for j in jobs})
    progress = _Progress(len(jobs), quiet)
    todo = []
    for job in jobs:
        if store.get(job.key(version[job.solver])) is not None:
            progress(job, store.get(job.key(version[job.solver])), cached=True)
        else:
            todo.append(job)

    def planar_profile(job: Job) -> dict | None:
        if job.scene.state != "buckling":
            return None
        twin = Job(job.solver, _planar_twin(job.scene), job.resolution)
        return store.profiles(twin.key(version[job.solver])) or None

    def finish(job: Job, row: dict, prof: dict) -> None:
        row["key"], row["code_version"] = job.key(version[job.solver]), version[job.solver]
        store.put(row, prof)
        progress(job, row)

    # planar twins first so that buckling jobs find their profiles
    first = [j for j in todo if j.scene.state != "buckling"]
    second = [j for j in todo if j.scene.state == "buckling"]
    for batch in (first, second):
        if n_workers > 1 and len(batch) > 1:
            # spawn, not fork: a worker forked after a threaded solve in this process can deadlock
            # (GNU OpenMP is not fork-safe; see repro.extremes.run_extreme)
            with ProcessPoolExecutor(max_workers=n_workers, mp_context=mp.get_context("spawn")) as pool:
                args = [(j, planar_profile(j)) for j in batch]
                for job, (row, prof) in zip(batch, pool.map(_worker, args)):
                    finish(job, row, prof)
        else:
            for job in batch:
                row, prof = solve_and_observe(job, planar_profile(job))
                finish(job, row, prof)


# ---------------------------------------------------------------------------------------------------
@dataclass
class ClaimResult:
    """The verdict of one claim for one solver, with its evidence."""

    claim: str
    solver: str
    verdict: str
    reason: str
    value: float = math.nan
    u_fit: float = math.nan
    u_disc: float = math.nan
    uncertainty: float = math.nan
    observed_order: float = math.nan
    paper_value: float = math.nan
    tolerance: float = math.nan
    wall_time: float = 0.0
    converged: bool = False
    level_values: str = ""
    evidence: str = ""
    agreement: str = ""


class _Missing(Exception):
    pass


def _value_at_level(c: Claim, observable: str, rows: Callable[[str, int], list[dict]], level: int
                    ) -> tuple[float, float]:
    """The claim's number (and its regression standard error) on one ladder level."""
    main = rows(c.scenes, level)
    if c.fit == "mesh_variation":
        return math.nan, 0.0

    def obs(r: dict, name: str) -> float:
        v = r.get(name, math.nan)
        return float(v) if v is not None else math.nan

    ys = np.array([obs(r, observable) for r in main])
    u = np.array([obs(r, observable + "_stderr") for r in main])
    if c.combine:
        ref = rows(c.reference, level)
        b = np.array([obs(r, observable) for r in ref])
        ys = ys / b if c.combine == "ratio" else (b - ys) / np.abs(b)
    if c.fit == "value":
        return float(ys[0]), float(u[0]) if np.isfinite(u[0]) else 0.0
    if c.fit in ("greater", "less"):
        i = int(np.nanargmin(ys) if c.fit == "greater" else np.nanargmax(ys))
        return float(ys[i]), float(u[i]) if np.isfinite(u[i]) else 0.0
    if c.fit == "spread":
        mean = float(np.mean(ys))
        return float((ys.max() - ys.min()) / abs(mean)), 0.0
    if c.fit == "power_law":
        param = SCENE_SETS[c.scenes].parameter
        xname = c.x or param
        xs = np.array([obs(r, xname) for r in main])
        f = fit_power_law(xs, ys)
        return f.value, f.stderr
    raise ValueError(c.fit)


def evaluate(c: Claim, solver: str, store: Store, tier: str, version: str | None = None,
             scale_T: float = 1.0) -> ClaimResult:
    """Verdict of claim ``c`` for ``solver`` from the stored observations of ``tier``
    (``scale_T`` ≠ 1: of its small-strain twin, every T̃ multiplied by ``scale_T``)."""
    res = ClaimResult(c.id, solver, V.SKIPPED, "", paper_value=c.paper_value, tolerance=c.tolerance)
    if solver not in c.solvers:
        res.reason = "claim not defined for this solver"
        return res
    missing = [s for s in c.needs if s not in get_solver(solver).states]
    if missing:
        res.reason = f"not runnable yet: needs {', '.join(missing)}"
        return res
    version = version or code_version(solver)
    used: list[dict] = []

    def rows(set_name: str, level: int) -> list[dict]:
        scenes = claim_scenes(c, set_name, scale_T)
        out = []
        for sc in scenes:
            r = store.get(Job(solver, sc, resolution_for(solver, c, tier, level)).key(version))
            if r is None:
                raise _Missing(f"no stored observation for {sc.state} L={sc.L:g} T={sc.T:g} at level {level}")
            out.append(r)
            used.append(r)
        return out

    try:
        for level in LADDER:
            for set_name in (c.scenes, c.reference):
                if set_name:
                    rows(set_name, level)
    except _Missing as exc:
        res.verdict, res.reason = V.INCONCLUSIVE, str(exc)
        return res
    res.wall_time = float(sum(float(r.get("wall_time", 0.0)) for r in {id(r): r for r in used}.values()))
    failed = [r for r in used if r.get("status") != "ok"]
    unconv = [r for r in used if r.get("status") == "ok" and not bool(r.get("converged"))]
    res.converged = not failed and not unconv
    if failed:
        r = failed[0]
        res.verdict, res.reason = V.INCONCLUSIVE, f"solve failed ({r['state']} L={r['L']:g} level {r['level']}): {r['message']}"
        return res
    if unconv:
        r = unconv[0]
        res.verdict, res.reason = V.INCONCLUSIVE, (f"not converged ({r['state']} L={r['L']:g} level {r['level']}, "
                                                   f"{r['iterations']} iterations, residual {r['residual']:.2g}): {r['message']}")
        return res

    kind = {"greater": "greater", "less": "less"}.get(c.fit, "target")
    if c.fit == "mesh_variation":
        worst, parts = 0.0, []
        for name in c.observables:
            vals = [float(rows(c.scenes, lv)[0].get(name, math.nan)) for lv in LADDER]
            rel = max(abs(v - vals[-1]) / abs(vals[-1]) for v in vals[:-1])
            parts.append(f"{name}: " + ", ".join(f"{v:.6g}" for v in vals) + f" (max rel. change {rel:.2g})")
            worst = max(worst, rel) if math.isfinite(rel) else math.inf
        res.value, res.u_fit, res.u_disc, res.uncertainty = worst, 0.0, 0.0, 0.0
        res.level_values = "; ".join(parts)
        d = V.decide(kind, worst, 0.0, c.paper_value, c.tolerance)
        res.verdict, res.reason = d.verdict, d.reason
        res.evidence = f"levels {_ladder_text(solver, c, tier)}: " + res.level_values
        return res

    def number(observable: str) -> tuple[float, float, float, float, list[float]]:
        vals, ufit = [], 0.0
        for lv in LADDER:
            v, u = _value_at_level(c, observable, rows, lv)
            vals.append(v)
            ufit = u
        udisc, order, _ = richardson(vals)
        return vals[-1], ufit, udisc, order, vals

    try:
        value, ufit, udisc, order, vals = number(c.observable)
    except FitRefused as exc:
        res.verdict, res.reason = V.INCONCLUSIVE, f"fit refused: {exc}"
        return res
    res.value, res.u_fit, res.u_disc, res.observed_order = value, ufit, udisc, order
    res.uncertainty = V.combine(ufit, udisc)
    res.level_values = ", ".join(f"{v:.6g}" for v in vals)
    d = V.decide(kind, value, res.uncertainty, c.paper_value, c.tolerance)
    res.verdict, res.reason = d.verdict, d.reason
    ev = [f"ladder (levels {_ladder_text(solver, c, tier)}): {res.level_values}; observed order {order:.2f}"]
    for comp in c.companions:
        try:
            v, uf, ud, _, cv = number(comp)
            dc = V.decide(kind, v, V.combine(uf, ud), c.paper_value, c.tolerance)
            ev.append(f"{comp} = {v:.6g} ± {V.combine(uf, ud):.2g} ({dc.verdict} against the same rule)")
        except (FitRefused, KeyError, ValueError) as exc:
            ev.append(f"{comp}: not available ({exc})")
    res.evidence = "; ".join(ev)
    return res


def apply_agreement(results: list[ClaimResult], twins: dict[str, ClaimResult] | None = None) -> None:
    """Cross-solver check: disagreement beyond the error bars turns a PASS/FAIL into INCONCLUSIVE.

    NOTE: the solvers integrate different kinematics (``fem`` small strain, ``dmesh`` Green–Lagrange),
    which differ at O(T̃) by physics, not by error.  So the agreement of the *numerics* is checked where
    the models coincide: a geometrically nonlinear solver is represented by its small-strain twin (the
    same claim with every T̃ multiplied by ``SMALL_STRAIN_FACTOR``) when one is given in ``twins``.  Each
    verdict itself stays at the claim's own T̃, and the departure is reported, not absorbed.  The twin's
    value is the linear extrapolation to T̃ → 0 (``_small_strain_limit``).
    """
    twins = twins or {}
    by_claim: dict[str, list[ClaimResult]] = {}
    for r in results:
        by_claim.setdefault(r.claim, []).append(r)
    for rs in by_claim.values():
        ran = [r for r in rs if r.verdict in (V.PASS, V.FAIL, V.INCONCLUSIVE) and math.isfinite(r.value)]
        if len(ran) < 2:
            for r in rs:
                r.agreement = "n/a (one solver)" if ran else "n/a"
            continue
        a, b = ran[0], ran[1]
        if _claim_fit(a.claim) == "mesh_variation":  # a property of each solver's own meshes
            for r in rs:
                r.agreement = "n/a (mesh variation is per solver)"
            continue
        ca, cb = twins.get(a.solver, a), twins.get(b.solver, b)
        if not (math.isfinite(ca.value) and math.isfinite(cb.value)):
            ca, cb = a, b
        if not (math.isfinite(ca.uncertainty) and math.isfinite(cb.uncertainty)):
            for r in (a, b):
                r.agreement = (f"not checkable: an uncertainty is not finite ({a.solver} {a.value:.4g} ± "
                               f"{a.uncertainty:.2g}, {b.solver} {b.value:.4g} ± {b.uncertainty:.2g})")
            continue
        ok = V.agree(ca.value, ca.uncertainty, cb.value, cb.uncertainty)
        label = lambda r, c: f"{r.solver}{' (T̃ → 0 twin)' if c is not r else ''}"  # noqa: E731
        text = (f"{'agree' if ok else 'DISAGREE'}: |{label(a, ca)} {ca.value:.4g} − {label(b, cb)} {cb.value:.4g}| "
                f"{'≤' if ok else '>'} 2·√(u₁²+u₂²) = {2 * V.combine(ca.uncertainty, cb.uncertainty):.2g}")
        for r, c in ((a, ca), (b, cb)):
            r.agreement = text
            if c is not r:
                r.evidence += (f"; geometric-nonlinearity departure at the claim's T̃: {r.value - c.value:+.3g} "
                               f"(T̃ → 0 twin {c.value:.6g} ± {c.uncertainty:.2g})")
            if not ok and r.verdict in (V.PASS, V.FAIL):
                r.reason = f"solvers disagree (would be {r.verdict}: {r.reason})"
                r.verdict = V.INCONCLUSIVE


def _small_strain_limit(at_T: ClaimResult, at_fT: ClaimResult, f: float = SMALL_STRAIN_FACTOR) -> ClaimResult:
    """Linear extrapolation to T̃ → 0 from the claim at T̃ and at f·T̃: v₀ = v(fT) − f (v(T) − v(fT))/(1 − f).

    It removes the O(T̃) term of the Green–Lagrange departure exactly (leaving O(f T̃²)).
    """
    out = ClaimResult(**asdict(at_fT))
    if math.isfinite(at_T.value) and math.isfinite(at_fT.value):
        g = f / (1.0 - f)
        out.value = at_fT.value - g * (at_T.value - at_fT.value)
        out.uncertainty = V.combine(at_fT.uncertainty, g * at_T.uncertainty, g * at_fT.uncertainty)
    return out


def _claim_fit(claim_id: str) -> str:
    from repro.claims import by_id

    try:
        return by_id(claim_id).fit
    except KeyError:
        return ""


def evaluate_claim(c: Claim, store: Store, tier: str, solvers: Iterable[str] = SOLVER_NAMES,
                   n_workers: int = 1, quiet: bool = False, version: dict[str, str] | None = None
                   ) -> list[ClaimResult]:
    """Solve what claim ``c`` needs for every solver (and the small-strain twins), then judge it.

    The one function behind both ``python -m repro run`` and ``tests/test_claims.py``.  All solvers
    capable of the claim are solved, whatever ``solvers`` says, because agreement needs both; the
    results are returned for ``solvers`` only.
    """
    ver = version or versions()
    results, twins = [], {}
    for s in SOLVER_NAMES:
        capable = s in c.solvers and set(c.needs) <= set(get_solver(s).states)
        if capable:
            run_jobs(store, jobs_for([c], [s], tier), n_workers, quiet, ver)
        results.append(evaluate(c, s, store, tier, ver[s]))
        # NOTE: no twin for tension-field claims: a dmesh TFT solve costs as much at T̃·1e-4 as at T̃ (tens of
        # seconds), and the small-strain limit of the relaxed sheet is itself what tft_contraction_exponent
        # asks about; there the solvers are compared at the claim's T̃ as they are.
        if capable and not get_solver(s).small_strain and "tension_field" not in c.needs:
            run_jobs(store, jobs_for([c], [s], tier, SMALL_STRAIN_FACTOR), n_workers, quiet, ver)
            twins[s] = _small_strain_limit(results[-1], evaluate(c, s, store, tier, ver[s], SMALL_STRAIN_FACTOR))
    apply_agreement(results, twins)
    wanted = set(solvers)
    return [r for r in results if r.solver in wanted]


def select(expr: str | None, claims: Iterable[Claim] = CLAIMS, solvers: Iterable[str] = SOLVER_NAMES
           ) -> list[tuple[Claim, str]]:
    """(claim, solver) pairs whose name ``<solver>-<claim id>`` matches a pytest-style -k expression."""
    from repro.kexpr import matches

    return [(c, s) for c in claims for s in solvers if not expr or matches(expr, f"{s}-{c.id}")]


def run(expr: str | None = None, tier: str = "ci", solvers: Iterable[str] = SOLVER_NAMES,
        base: Path | str = "results", n_workers: int = 1, quiet: bool = False) -> pd.DataFrame:
    """Run the selected claims on ``tier``: solve what is missing, evaluate, store and return the table."""
    pairs = select(expr, CLAIMS, tuple(solvers))
    store = Store(results_dir(tier, base))
    ver = versions()
    results: list[ClaimResult] = []
    for c in dict.fromkeys(c for c, _ in pairs):
        results += evaluate_claim(c, store, tier, [s for c2, s in pairs if c2 is c], n_workers, quiet, ver)
    df = pd.DataFrame([asdict(r) for r in results])
    old = store.claims()
    if not old.empty:
        keep = ~old.set_index(["claim", "solver"]).index.isin(df.set_index(["claim", "solver"]).index)
        df = pd.concat([old[keep], df], ignore_index=True)
    store.write_claims(df)
    return df
