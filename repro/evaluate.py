"""Evaluation: stored observations → one claim's number on each ladder level → its verdict.

The claim's number on a level is its ``fit`` (``repro.fit.FITS``) of the observable over the sweep,
after the ``combine`` with the reference state where the claim has one (``COMBINES``; a
``profile_deviation`` compares stored profiles over s).  The finest level's discretization error is the
grid-convergence estimate over the ladder (``repro.fit.richardson``).  ``ClaimResult`` is structured:
numbers stay numbers, and the report formats them when it renders.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from repro import verdict as V
from repro.branches import study_scenes
from repro.claims import Claim
from repro.fit import COMBINES, FitRefused, claim_number, ladder_error
from repro.plan import LADDER, Job, claim_scenes, ladder_text, reference_scenes, resolution_for
from repro.results import UNDER_RESOLVED, Store, code_version
from repro.scenes import SCENE_SETS
from repro.studies import branch_minima
from solvers import get_solver

__all__ = ["ClaimResult", "COMBINES", "evaluate", "MissingObservation"]


def _profile_deviation(a: np.ndarray, b: np.ndarray) -> float:
    """max over s of |a(s) − b(s)|: two profiles on the same s grid (same L̃)."""
    return float(np.max(np.abs(np.asarray(a, float) - np.asarray(b, float))))


@dataclass
class ClaimResult:
    """The verdict of one claim for one solver, with its evidence.

    ``solver_verdict`` is this solver's own verdict against the paper; ``verdict`` is the same after
    the cross-solver check (a PASS/FAIL becomes INCONCLUSIVE when the solvers disagree).  A refuted
    claim's test reads ``solver_verdict``, every other claim's test reads ``verdict``
    (``repro.verdict.RULES``).
    """

    claim: str
    solver: str
    verdict: str
    reason: str
    tier: str = ""
    code_version: str = ""
    solver_verdict: str = ""
    value: float = math.nan
    u_fit: float = math.nan
    u_disc: float = math.nan
    uncertainty: float = math.nan
    observed_order: float = math.nan
    order_measured: bool = False
    paper_value: float = math.nan
    tolerance: float = math.nan
    wall_time: float = 0.0
    converged: bool = False
    levels: list[int] = field(default_factory=list)
    level_values: list[float] = field(default_factory=list)
    evidence: str = ""
    agreement: str = ""
    agreement_text: str = ""

    def record(self) -> dict:
        """One row of claims.csv: lists as JSON (numbers at full precision), the rest as they are."""
        from dataclasses import asdict

        row = asdict(self)
        row["levels"] = json.dumps(self.levels)
        row["level_values"] = json.dumps([float(v) for v in self.level_values])
        return row


class MissingObservation(Exception):
    """A stored observation the claim needs is not there (not solved yet)."""


def _obs(r: dict, name: str) -> float:
    v = r.get(name, math.nan)
    return float(v) if v is not None else math.nan


def evaluate(c: Claim, solver: str, store: Store, tier: str, version: str | None = None,
             scale_T: float = 1.0) -> ClaimResult:
    """Verdict of claim ``c`` for ``solver`` from the stored observations of ``tier``
    (``scale_T`` ≠ 1: of its small-strain twin, every T̃ multiplied by ``scale_T``)."""
    version = version or code_version(solver)
    res = ClaimResult(c.id, solver, V.SKIPPED, "", tier=tier, code_version=version, paper_value=c.paper_value,
                      tolerance=c.tolerance)
    if solver not in c.solvers:
        res.reason = "claim not defined for this solver"
        return _done(res)
    if get_solver(solver).unavailable:
        res.reason = f"solver not available here: {get_solver(solver).unavailable}"
        return _done(res)
    missing = [s for s in c.needs if s not in get_solver(solver).states]
    if missing:
        res.reason = f"not runnable yet: needs {', '.join(missing)}"
        return _done(res)
    res.levels = [resolution_for(solver, c, tier, lv).level for lv in LADDER]
    used: dict[str, dict] = {}
    main_scenes = claim_scenes(c, tier, scale_T)
    ref_scenes = reference_scenes(c, tier, scale_T)

    def rows(scenes: tuple, level: int) -> list[dict]:
        out = []
        for sc in scenes:
            job = Job(solver, sc, resolution_for(solver, c, tier, level))
            r = store.get(job.key(version))
            if r is None:
                raise MissingObservation(f"no stored observation for {sc.state} L={sc.L:g} T={sc.T:g} "
                                         f"eps={sc.eps:.3g} at level {job.resolution.level:+d}")
            out.append(r)
            used[r["key"]] = r
        return out

    try:
        for level in LADDER:
            rows(main_scenes, level)
            rows(ref_scenes, level)
    except MissingObservation as exc:
        res.verdict, res.reason = V.INCONCLUSIVE, str(exc)
        return _done(res)
    res.wall_time = float(sum(float(r.get("wall_time", 0.0)) for r in used.values()))
    finest = resolution_for(solver, c, tier, LADDER[-1]).level
    coarse_unresolved = sorted({int(r["level"]) for r in used.values()
                                if r.get("status") == UNDER_RESOLVED and int(r["level"]) != finest})
    problem = _status_problem([r for r in used.values()
                               if not (r.get("status") == UNDER_RESOLVED and int(r["level"]) != finest)])
    res.converged = problem is None
    if problem:
        res.verdict, res.reason = V.INCONCLUSIVE, problem
        return _done(res)

    kind = {"greater": "greater", "less": "less"}.get(c.fit, "target")
    if c.fit == "mesh_variation":
        return _done(_mesh_variation(c, solver, tier, res, kind, lambda lv: rows(main_scenes, lv)[0]))

    branches = _BranchTerms(c, solver, tier, store, main_scenes, scale_T)

    def at_level(observable: str, level: int) -> tuple[float, float]:
        main = rows(main_scenes, level)
        ys = np.array([_obs(r, observable) for r in main])
        u = np.array([_obs(r, observable + "_stderr") for r in main])
        spread = branches.spread(observable)
        if c.combine == "profile_deviation":
            ref = rows(ref_scenes, level)
            ys = np.array([_profile_deviation(store.profiles(a["key"])[observable],
                                              store.profiles(b["key"])[observable])
                           for a, b in _pairs(main, ref)])
        elif c.combine:
            ref = rows(ref_scenes, level)
            ref_name = c.reference_observable or observable
            f = COMBINES[c.combine]
            ys = np.array([f(_obs(a, observable), _obs(b, ref_name)) for a, b in _pairs(main, ref)])
            # the branch spread of the observable, carried through the combine
            spread = np.array([abs(f(_obs(a, observable) + ds, _obs(b, ref_name)) - y) if ds else 0.0
                               for (a, b), ds, y in zip(_pairs(main, ref), spread, ys)])
        if c.combine != "profile_deviation":
            u = np.hypot(np.where(np.isfinite(u), u, 0.0), spread)
        xs = (np.array([_obs(r, c.x or SCENE_SETS[c.scenes].parameter) for r in main])
              if c.fit == "power_law" else ys)
        return claim_number(c.fit, xs, ys, u)

    def number(observable: str) -> tuple[float, float, float, float, list[float]]:
        vals, ufit = [], 0.0
        for lv in LADDER:
            v, ufit = at_level(observable, lv)
            vals.append(v)
        udisc, order, _ = ladder_error(vals, bool(coarse_unresolved))
        return vals[-1], ufit, udisc, order, vals

    try:
        value, ufit, udisc, order, vals = number(c.observable)
    except (FitRefused, KeyError) as exc:
        res.verdict, res.reason = V.INCONCLUSIVE, f"fit refused: {exc}"
        return _done(res)
    res.value, res.u_fit, res.u_disc, res.observed_order = value, ufit, udisc, order
    res.order_measured = math.isfinite(order)
    res.uncertainty = V.combine(ufit, udisc)
    res.level_values = vals
    d = V.decide(kind, value, res.uncertainty, c.paper_value, c.tolerance)
    res.verdict, res.reason = d.verdict, d.reason
    outside = dict(SCENE_SETS[c.scenes].outside_domain).get(tier)
    caveats = [outside] if outside else []
    caveats += branches.higher_branch
    if caveats and res.verdict in (V.PASS, V.FAIL):
        res.verdict = V.INCONCLUSIVE
        res.reason = f"indicative only, would be {d.verdict} ({d.reason}): {'; '.join(caveats)}"
    shown = ", ".join(f"{v:.6g}" for v in vals)
    order_text = (f"observed order {order:.2f}" if res.order_measured
                  else "observed order not measurable (GCI without an order)")
    if coarse_unresolved:
        order_text += (f"; levels {', '.join(f'{lv:+d}' for lv in coarse_unresolved)} do not resolve λ "
                       "(under-resolved), so the error is |finest − next| without an order")
    ev = [f"ladder (levels {ladder_text(solver, c, tier)}): {shown}; {order_text}"]
    for comp in c.companions:
        try:
            v, uf, ud, _, _ = number(comp)
            dc = V.decide(kind, v, V.combine(uf, ud), c.paper_value, c.tolerance)
            ev.append(f"{comp} = {v:.6g} ± {V.combine(uf, ud):.2g} ({dc.verdict} against the same rule)")
        except (FitRefused, KeyError, ValueError) as exc:
            ev.append(f"{comp}: not available ({exc})")
    ev += branches.evidence(c.observable)
    res.evidence = "; ".join(ev)
    return _done(res)


class _BranchTerms:
    """What the branch study (``repro.branches``) says about a claim's scenes, for one solver.

    Issues 10–11: the claims use the lowest-energy minimum; where minima with different values differ in
    energy by less than the energy's discretization error, the observable's uncertainty includes their
    spread.  So at each main scene that the study covers (``studies.branch_minima``): ``spread`` adds the
    spread of the observable over the near-degenerate minima to the point's error (every ladder level:
    the spread is the scene's, measured on the study's level), and ``higher_branch`` says where the
    default path — the claims' solves — sits above the lowest minimum by more than u_disc(U), which
    makes a PASS or FAIL INCONCLUSIVE (the claim would be judged on a higher branch).  Scenes the study
    does not cover (other T̃ or L̃, the small-strain twins) get no term."""

    def __init__(self, c: Claim, solver: str, tier: str, store: Store, scenes: tuple, scale_T: float) -> None:
        self.minima: list = [None] * len(scenes)
        self.eps = [sc.eps for sc in scenes]
        studied = set(study_scenes(tier)) if "wrinkled" in c.needs and scale_T == 1.0 else set()
        if any(sc in studied for sc in scenes):
            obs = store.observations()
            self.minima = [branch_minima(obs, tier, solver, sc.eps) if sc in studied else None
                           for sc in scenes]
        self.higher_branch = [
            f"at ε = {e:.3g} the default path is not the lowest-energy minimum (U higher by "
            f"{float(b.default.U) - float(b.lowest.U):.2g} > u_disc(U) = {b.u_disc:.2g}; lowest from start "
            f"{b.lowest.start}, λ = {float(b.lowest.wrinkle_wavelength):.4g})"
            for e, b in zip(self.eps, self.minima) if b is not None and not b.default_is_near_lowest]

    def spread(self, observable: str) -> np.ndarray:
        """Per scene: the observable's spread over the near-degenerate minima (0 where not studied)."""
        out = [b.spread(observable) if b is not None else 0.0 for b in self.minima]
        return np.array([v if math.isfinite(v) else 0.0 for v in out])

    def evidence(self, observable: str) -> list[str]:
        studied = [(e, b) for e, b in zip(self.eps, self.minima) if b is not None]
        if not studied:
            return []
        s = self.spread(observable)[[b is not None for b in self.minima]]
        parts = ", ".join(f"ε = {e:.3g}: {len(b.minima)} minim{'um' if len(b.minima) == 1 else 'a'}, "
                          f"spread {v:.2g}" for (e, b), v in zip(studied, s))
        return [f"branch study ({observable} over minima within u_disc(U) of the lowest): {parts}"]


def _pairs(main: list[dict], ref: list[dict]) -> list[tuple[dict, dict]]:
    """Each main row with its reference row (one reference broadcast to every main scene)."""
    return list(zip(main, ref)) if len(ref) == len(main) else [(a, ref[0]) for a in main]


def _status_problem(used: list[dict]) -> str | None:
    """Why stored rows cannot support a verdict (failed, under-resolved — on the finest level, the one
    the verdict reads —, not converged), or None."""
    for r in used:
        if r.get("status") == "error":
            return f"solve failed ({r['state']} L={r['L']:g} level {r['level']}): {r['message']}"
    for r in used:
        if r.get("status") == UNDER_RESOLVED:
            return f"{r['state']} eps={float(r['eps']):.3g} level {int(r['level']):+d}: {r['message']}"
    for r in used:
        if r.get("status") == "ok" and not bool(r.get("converged")):
            return (f"not converged ({r['state']} L={r['L']:g} level {r['level']}, "
                    f"{r['iterations']} iterations, residual {r['residual']:.2g}): {r['message']}")
    return None


def _mesh_variation(c: Claim, solver: str, tier: str, res: ClaimResult, kind: str,
                    row_at: Callable[[int], dict]) -> ClaimResult:
    """The largest relative change of ``c.observables`` between the ladder's meshes (App. A)."""
    worst, parts = 0.0, []
    for name in c.observables:
        vals = [float(row_at(lv).get(name, math.nan)) for lv in LADDER]
        rel = max(abs(v - vals[-1]) / abs(vals[-1]) for v in vals[:-1])
        parts.append(f"{name}: " + ", ".join(f"{v:.6g}" for v in vals) + f" (max rel. change {rel:.2g})")
        worst = max(worst, rel) if math.isfinite(rel) else math.inf
    res.value, res.u_fit, res.u_disc, res.uncertainty = worst, 0.0, 0.0, 0.0
    d = V.decide(kind, worst, 0.0, c.paper_value, c.tolerance)
    res.verdict, res.reason = d.verdict, d.reason
    res.evidence = f"levels {ladder_text(solver, c, tier)}: " + "; ".join(parts)
    return res


def _done(res: ClaimResult) -> ClaimResult:
    res.solver_verdict = res.verdict
    return res
