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
from dataclasses import asdict, dataclass, replace
from typing import Callable, NamedTuple

import numpy as np

from repro import verdict as V
from repro import versions
from repro.branches import study_scenes
from repro.claims import Claim
from repro.fit import COMBINES, FitRefused, claim_number, ladder_error
from repro.plan import LADDER, Job, claim_scenes, ladder_text, reference_scenes, resolution_for
from repro.results import UNDER_RESOLVED, Store
from repro.scenes import SCENE_SETS
from repro.studies import branch_minima
from solvers import get_solver

__all__ = ["ClaimResult", "COMBINES", "evaluate", "MissingObservation"]


def _profile_deviation(a: np.ndarray, b: np.ndarray) -> float:
    """max over s of |a(s) − b(s)|: two profiles on the same s grid (same L̃)."""
    return float(np.max(np.abs(np.asarray(a, float) - np.asarray(b, float))))


@dataclass(frozen=True)
class ClaimResult:
    """The verdict of one claim for one solver, with its evidence (frozen: a later step, such as the
    cross-solver check, returns a new record, ``dataclasses.replace``).

    ``solver_verdict`` is this solver's own verdict against the paper; ``verdict`` is the same after
    the cross-solver check (a PASS/FAIL becomes INCONCLUSIVE when the solvers disagree).  A refuted
    claim's test reads ``solver_verdict``, every other claim's test reads ``verdict``
    (``repro.verdict.RULES``).  ``missing``: the verdict is INCONCLUSIVE because a stored observation
    it needs is not there (not solved yet); the runner reads it, and it is not a column of claims.csv.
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
    levels: tuple[int, ...] = ()
    level_values: tuple[float, ...] = ()
    evidence: str = ""
    agreement: str = ""
    agreement_text: str = ""
    missing: bool = False

    def record(self) -> dict:
        """One row of claims.csv: lists as JSON (numbers at full precision), the rest as they are."""
        row = asdict(self)
        del row["missing"]
        row["levels"] = json.dumps(list(self.levels))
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
    (``scale_T`` ≠ 1: of its small-strain twin, every T̃ multiplied by ``scale_T``).

    The steps: can the solver run the claim at all (``_skip_reason``); are its rows stored
    (``_Rows.every_level``) and can they support a verdict (``_status_problem``); the claim's number on
    each ladder level and its errors (``_ladder_number``); the verdict and its caveats (``_judge``); the
    evidence (``_evidence``).  Each step returns its part; the record is built from them."""
    version = version or versions.code_version(solver)
    res = ClaimResult(c.id, solver, V.SKIPPED, "", tier=tier, code_version=version, paper_value=c.paper_value,
                      tolerance=c.tolerance)
    skip = _skip_reason(c, solver)
    if skip:
        return _done(replace(res, reason=skip))
    res = replace(res, levels=tuple(resolution_for(solver, c, tier, lv).level for lv in LADDER))
    rows = _Rows(c, solver, store, tier, version, scale_T)
    try:
        used = rows.every_level()
    except MissingObservation as exc:
        return _done(replace(res, verdict=V.INCONCLUSIVE, reason=str(exc), missing=True))
    finest = resolution_for(solver, c, tier, LADDER[-1]).level
    coarse_unresolved = sorted({int(r["level"]) for r in used
                                if r.get("status") == UNDER_RESOLVED and int(r["level"]) != finest})
    problem = _status_problem([r for r in used
                               if not (r.get("status") == UNDER_RESOLVED and int(r["level"]) != finest)])
    res = replace(res, wall_time=float(sum(float(r.get("wall_time", 0.0)) for r in used)),
                  converged=problem is None)
    if problem:
        return _done(replace(res, verdict=V.INCONCLUSIVE, reason=problem))

    kind = {"greater": "greater", "less": "less"}.get(c.fit, "target")
    if c.fit == "mesh_variation":
        return _done(_mesh_variation(c, solver, tier, res, kind, lambda lv: rows.main(lv)[0]))

    branches = _BranchTerms(c, solver, tier, store, rows.main_scenes, scale_T)
    try:
        n = _ladder_number(c, rows, branches, c.observable, bool(coarse_unresolved))
    except (FitRefused, KeyError) as exc:
        return _done(replace(res, verdict=V.INCONCLUSIVE, reason=f"fit refused: {exc}"))
    verdict, reason = _judge(c, tier, kind, n, branches)
    return _done(replace(res, verdict=verdict, reason=reason, value=n.value, u_fit=n.u_fit, u_disc=n.u_disc,
                         observed_order=n.order, order_measured=n.order_measured,
                         uncertainty=n.uncertainty, level_values=n.values,
                         evidence=_evidence(c, solver, tier, kind, n, coarse_unresolved, rows, branches)))


def _skip_reason(c: Claim, solver: str) -> str:
    """Why ``solver`` cannot run claim ``c`` here (the claim is then SKIPPED), or "" if it can."""
    if solver not in c.solvers:
        return "claim not defined for this solver"
    if get_solver(solver).unavailable:
        return f"solver not available here: {get_solver(solver).unavailable}"
    missing = [s for s in c.needs if s not in get_solver(solver).states]
    if missing:
        return f"not runnable yet: needs {', '.join(missing)}"
    return ""


class _Rows:
    """The stored rows a claim reads for one solver: its scenes (``main``) and reference scenes
    (``ref``) on a ladder level, looked up under ``version``; a row not stored raises
    ``MissingObservation``."""

    def __init__(self, c: Claim, solver: str, store: Store, tier: str, version: str, scale_T: float) -> None:
        self.c, self.solver, self.store, self.tier, self.version = c, solver, store, tier, version
        self.main_scenes = claim_scenes(c, tier, scale_T)
        self.ref_scenes = reference_scenes(c, tier, scale_T)

    def of(self, scenes: tuple, level: int) -> list[dict]:
        out = []
        for sc in scenes:
            job = Job(self.solver, sc, resolution_for(self.solver, self.c, self.tier, level))
            r = self.store.get(job.key(self.version))
            if r is None:
                raise MissingObservation(f"no stored observation for {sc.state} L={sc.L:g} T={sc.T:g} "
                                         f"eps={sc.eps:.3g} at level {job.resolution.level:+d}")
            out.append(r)
        return out

    def main(self, level: int) -> list[dict]:
        return self.of(self.main_scenes, level)

    def ref(self, level: int) -> list[dict]:
        return self.of(self.ref_scenes, level)

    def every_level(self) -> list[dict]:
        """Every row the claim reads, each once, in the order first read (level by level, the main
        scenes before the reference ones)."""
        used = {r["key"]: r for level in LADDER for r in self.main(level) + self.ref(level)}
        return list(used.values())


class _Number(NamedTuple):
    """A claim's number: the finest level's value, its regression error (``u_fit``, the finest level's
    fit), the discretization error over the ladder (``u_disc``) with its observed order, and the value
    on each level, coarse to fine."""

    value: float
    u_fit: float
    u_disc: float
    order: float
    values: tuple[float, ...]

    @property
    def uncertainty(self) -> float:
        return V.combine(self.u_fit, self.u_disc)

    @property
    def order_measured(self) -> bool:
        return math.isfinite(self.order)


def _level_number(c: Claim, rows: _Rows, branches: _BranchTerms, observable: str,
                  level: int) -> tuple[float, float]:
    """The claim's fit of ``observable`` over its sweep on one ladder level (after the ``combine`` with
    the reference state), with its regression error; each point's error includes the branch spread."""
    main = rows.main(level)
    ys = np.array([_obs(r, observable) for r in main])
    u = np.array([_obs(r, observable + "_stderr") for r in main])
    spread = branches.spread(observable)
    if c.combine == "profile_deviation":
        ref = rows.ref(level)
        ys = np.array([_profile_deviation(rows.store.profiles(a["key"])[observable],
                                          rows.store.profiles(b["key"])[observable])
                       for a, b in _pairs(main, ref)])
    elif c.combine:
        ref = rows.ref(level)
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


def _ladder_number(c: Claim, rows: _Rows, branches: _BranchTerms, observable: str,
                   coarse_unresolved: bool) -> _Number:
    """``_level_number`` on every ladder level, and the ladder's discretization error
    (``repro.fit.ladder_error``)."""
    fits = [_level_number(c, rows, branches, observable, lv) for lv in LADDER]
    vals = [v for v, _ in fits]
    udisc, order, _ = ladder_error(vals, coarse_unresolved)
    return _Number(vals[-1], fits[-1][1], udisc, order, tuple(vals))


def _judge(c: Claim, tier: str, kind: str, n: _Number, branches: _BranchTerms) -> tuple[str, str]:
    """(verdict, reason) of the claim's number against the paper (``repro.verdict.decide``); a PASS or
    FAIL is only indicative — INCONCLUSIVE — where the tier's scenes lie outside the claim's domain or
    the default path is on a higher branch."""
    d = V.decide(kind, n.value, n.uncertainty, c.paper_value, c.tolerance)
    outside = dict(SCENE_SETS[c.scenes].outside_domain).get(tier)
    caveats = ([outside] if outside else []) + branches.higher_branch
    if caveats and d.verdict in (V.PASS, V.FAIL):
        return V.INCONCLUSIVE, f"indicative only, would be {d.verdict} ({d.reason}): {'; '.join(caveats)}"
    return d.verdict, d.reason


def _evidence(c: Claim, solver: str, tier: str, kind: str, n: _Number, coarse_unresolved: list[int],
              rows: _Rows, branches: _BranchTerms) -> str:
    """The evidence line: the ladder's values and observed order, each companion observable judged by
    the same rule, and the branch study's spread."""
    shown = ", ".join(f"{v:.6g}" for v in n.values)
    order_text = (f"observed order {n.order:.2f}" if n.order_measured
                  else "observed order not measurable (GCI without an order)")
    if coarse_unresolved:
        order_text += (f"; levels {', '.join(f'{lv:+d}' for lv in coarse_unresolved)} do not resolve λ "
                       "(under-resolved), so the error is |finest − next| without an order")
    ev = [f"ladder (levels {ladder_text(solver, c, tier)}): {shown}; {order_text}"]
    for comp in c.companions:
        try:
            m = _ladder_number(c, rows, branches, comp, bool(coarse_unresolved))
            dc = V.decide(kind, m.value, m.uncertainty, c.paper_value, c.tolerance)
            ev.append(f"{comp} = {m.value:.6g} ± {m.uncertainty:.2g} ({dc.verdict} against the same rule)")
        except (FitRefused, KeyError, ValueError) as exc:
            ev.append(f"{comp}: not available ({exc})")
    ev += branches.evidence(c.observable)
    return "; ".join(ev)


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
    """``res`` judged by the largest relative change of ``c.observables`` between the ladder's meshes
    (App. A)."""
    worst, parts = 0.0, []
    for name in c.observables:
        vals = [float(row_at(lv).get(name, math.nan)) for lv in LADDER]
        rel = max(abs(v - vals[-1]) / abs(vals[-1]) for v in vals[:-1])
        parts.append(f"{name}: " + ", ".join(f"{v:.6g}" for v in vals) + f" (max rel. change {rel:.2g})")
        worst = max(worst, rel) if math.isfinite(rel) else math.inf
    d = V.decide(kind, worst, 0.0, c.paper_value, c.tolerance)
    return replace(res, value=worst, u_fit=0.0, u_disc=0.0, uncertainty=0.0, verdict=d.verdict,
                   reason=d.reason, evidence=f"levels {ladder_text(solver, c, tier)}: " + "; ".join(parts))


def _done(res: ClaimResult) -> ClaimResult:
    """The record with this solver's own verdict (``solver_verdict``) set: before the cross-solver check."""
    return replace(res, solver_verdict=res.verdict)
