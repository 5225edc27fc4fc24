"""The fit behind one claim, drawn from ``claims.csv`` and ``observations.csv`` (the report shows one per
claim).

* ``power_law`` — the claim's number on each sweep point of the finest level (log–log), with its
  discretization error (the spread of that point over the ladder, ``repro.fit.richardson``); the fitted
  line y = c·x^p with p from ``claims.csv`` and its band p ± 2u (u: the claim's uncertainty); the
  paper's exponent through the same points;
* ``spread`` — the points, their mean and the band the tolerance allows (max − min ≤ tol·|mean|);
* ``greater`` / ``less`` / ``value`` over a sweep — the points against the paper's bound or value;
* a single-scene claim — its number on each level of the ladder (``level_values``) against the number of
  triangles, the finest with ± 2u, and the paper's value ± tolerance.

The claim's number on a sweep point is the observable, or its ``combine`` with the ``reference`` state's
row of the same scene and level (``repro.fit.COMBINES``; ``profile_deviation``: max_s |a(s) − b(s)|),
as ``repro.evaluate`` computes it.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pandas as pd

from repro.claims import Claim, by_id
from repro.fit import COMBINES, FitRefused, fit_power_law, richardson
from repro.plan import LADDER, claim_scenes, reference_scenes, resolution_for
from repro.results import Store
from repro.scenes import SCENE_SETS
from repro.verdict import COVERAGE

from ._common import EPS_C, logscale, pyplot, save, scene_rows, solver_style

__all__ = ["fit_plot", "claim_points", "ylabel"]


def _row(obs: pd.DataFrame, scene, solver: str, level: int) -> pd.Series | None:
    rows = scene_rows(obs, scene)
    rows = rows[(rows.solver == solver) & (rows.level == level)]
    return None if rows.empty else rows.iloc[-1]


def _number(c: Claim, store: Store, a: pd.Series, b: pd.Series | None) -> float:
    """The claim's number on one scene: the observable, or its combine with the reference row ``b``."""
    if c.combine == "profile_deviation":
        pa, pb = store.profiles(a.key), store.profiles(b.key) if b is not None else {}
        if c.observable not in pa or c.observable not in pb:
            return math.nan
        return float(
            np.max(np.abs(np.asarray(pa[c.observable], float) - np.asarray(pb[c.observable], float)))
        )
    va = float(a.get(c.observable, math.nan))
    if not c.combine:
        return va
    if b is None:
        return math.nan
    return float(COMBINES[c.combine](va, float(b.get(c.reference_observable or c.observable, math.nan))))


def claim_points(store: Store, c: Claim, solver: str) -> pd.DataFrame:
    """One row per sweep point of claim ``c`` for ``solver``: x (the fit's abscissa: ``c.x`` or the sweep
    parameter), y (the claim's number on the finest stored ladder level), u (its discretization error over
    the ladder; NaN on one level), the level used.  Empty when nothing is stored."""
    tier = store.tier
    obs = store.observations()
    if obs.empty:
        return pd.DataFrame()
    levels = [resolution_for(solver, c, tier, lv).level for lv in LADDER]
    main, ref = claim_scenes(c, tier), reference_scenes(c, tier)
    param = c.x or SCENE_SETS[c.scenes].parameter
    out = []
    for i, sc in enumerate(main):
        rsc = ref[i] if len(ref) == len(main) else (ref[0] if ref else None)
        vals, x, used = [], math.nan, None
        for lv in levels:
            a = _row(obs, sc, solver, lv)
            b = _row(obs, rsc, solver, lv) if rsc is not None else None
            if a is None or (c.combine and b is None):
                continue
            y = _number(c, store, a, b)
            if not math.isfinite(y):
                continue
            vals.append(y)
            x = float(a.get(param, getattr(sc, param, math.nan))) if param else math.nan
            used = lv
        if vals:
            err = richardson(vals)[0] if len(vals) > 1 else math.nan
            out.append({"x": x, "y": vals[-1], "u": err if math.isfinite(err) else math.nan, "level": used})
    return pd.DataFrame(out)


def ylabel(c: Claim) -> str:
    """What the claim's number is, in words short enough for an axis."""
    o, r = c.observable, c.reference_observable or c.observable
    ref = f"{r}[{c.reference}]"
    return {
        "": o,
        "ratio": f"{o} / {ref}",
        "gain_fraction": f"({ref} − {o}) / |{ref}|",
        "difference": f"{o} − {ref}",
        "abs_difference": f"|{o} − {ref}|",
        "profile_deviation": f"max_s |{o}(s) − {ref}(s)|",
    }[c.combine]


def _xlabel(c: Claim) -> tuple[str, float]:
    param = c.x or SCENE_SETS[c.scenes].parameter
    if param == "eps":
        return "ε / ε_c", EPS_C
    return {"T": "T̃", "L": "L̃", "nu": "ν"}.get(param, param), 1.0


def _claim_rows(store: Store, claim_id: str) -> pd.DataFrame:
    df = store.claims()
    return df[df.claim == claim_id] if not df.empty else df


def fit_plot(store: Store, claim_id: str, out: Path) -> Path | None:
    """Draw the fit of claim ``claim_id`` (every solver with a stored number) into ``out/fit_<id>.png``;
    None when the claim has no stored number (skipped, not run) or is a mesh-variation claim."""
    c = by_id(claim_id)
    rows = _claim_rows(store, claim_id)
    if c.fit == "mesh_variation" or rows.empty:
        return None
    rows = rows[rows.value.map(lambda v: isinstance(v, (int, float)) and math.isfinite(v))]
    if rows.empty:
        return None
    single = len(claim_scenes(c, store.tier)) == 1
    pts = {r.solver: claim_points(store, c, r.solver) for _, r in rows.iterrows()} if not single else {}
    if not single and all(p.empty for p in pts.values()):
        return None
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    xl, xs = _xlabel(c)
    note = []
    for _, r in rows.iterrows():
        st = solver_style(r.solver)
        col = st["color"]
        u2 = COVERAGE * float(r.uncertainty) if math.isfinite(float(r.uncertainty)) else math.nan
        note.append(
            f"{r.solver}: {float(r.value):.4g} ± {float(r.uncertainty):.2g} → {str(r.verdict).upper()}"
        )
        if single:
            _ladder(ax, r, st, u2)
            continue
        p = pts[r.solver]
        if p.empty:
            continue
        x, y, u = p.x.to_numpy() / xs, p.y.to_numpy(), np.nan_to_num(p.u.to_numpy())
        ax.errorbar(
            x,
            y,
            yerr=u,
            ls="none",
            marker=st["marker"],
            color=col,
            capsize=3,
            label=f"{r.solver} (finest converged level)",
        )
        if c.fit == "power_law":
            _power_law_lines(ax, x, y, float(r.value), u2, col, r.solver)
        elif c.fit == "spread" and len(y):
            m = float(np.mean(y))
            ax.axhline(m, color=col, lw=1, label=f"{r.solver}: mean")
            ax.axhspan(
                m - 0.5 * c.tolerance * abs(m),
                m + 0.5 * c.tolerance * abs(m),
                color=col,
                alpha=0.12,
                label=f"{r.solver}: spread allowed (tol {c.tolerance:g} of the mean)",
            )
    if single:
        ax.axhspan(
            c.paper_value - c.tolerance,
            c.paper_value + c.tolerance,
            color="gray",
            alpha=0.15,
            label="paper ± tolerance",
        )
        ax.axhline(c.paper_value, color="k", ls="--", lw=1, label=f"paper: {c.paper_value:.4g}")
        logscale(ax, "x")
        ax.set_xlabel("triangles (resolution ladder)")
    else:
        if c.fit == "power_law":
            allp = pd.concat([p for p in pts.values() if not p.empty])
            _paper_slope(ax, allp.x.to_numpy() / xs, allp.y.to_numpy(), c.paper_value)
            logscale(ax, "y")
        elif c.fit in ("greater", "less", "value"):
            ax.axhline(
                c.paper_value,
                color="k",
                ls="--",
                lw=1,
                label={"greater": f"claim: every point above {c.paper_value:.4g}",
                       "less": f"claim: every point below {c.paper_value:.4g}"}.get(c.fit, "paper"),
            )
        xv = pd.concat([p for p in pts.values() if not p.empty]).x.to_numpy() / xs
        if xv.size and np.all(xv > 0) and xv.max() / xv.min() > 3:
            logscale(ax, "x")
        ax.set_xlabel(xl)
    ax.set_ylabel(ylabel(c))
    paper = {
        "power_law": f"exponent {c.paper_value:.4g} ± {c.tolerance:g}",
        "spread": f"spread ≤ {c.tolerance:g}",
        "greater": f"> {c.paper_value:.4g}",
        "less": f"< {c.paper_value:.4g}",
    }.get(c.fit, f"{c.paper_value:.4g} ± {c.tolerance:g}")
    ax.set_title(f"{c.id}: {c.fit}; paper {paper}\n" + "; ".join(note), fontsize=8)
    ax.legend(fontsize=7)
    return save(fig, out, f"fit_{c.id}.png")


def _power_law_lines(ax, x: np.ndarray, y: np.ndarray, p: float, u2: float, col, solver: str) -> None:
    """The fitted y = c·x^p (p from claims.csv, c by least squares at fixed p) and its band p ± 2u."""
    ok = (x > 0) & (y > 0)
    if ok.sum() < 2:
        return
    lx, ly = np.log(x[ok]), np.log(y[ok])
    x0 = lx.mean()  # the band pivots at the points' centre, where the prefactor is best known
    lnc = float(np.mean(ly - p * lx))
    xx = np.linspace(lx.min(), lx.max(), 30)
    ax.plot(np.exp(xx), np.exp(lnc + p * xx), color=col, lw=1.5, label=f"{solver}: fit, exponent {p:.3g}")
    if math.isfinite(u2) and u2 > 0:
        pivot = lnc + p * x0
        lo = pivot + (p - u2) * (xx - x0)
        hi = pivot + (p + u2) * (xx - x0)
        ax.fill_between(
            np.exp(xx),
            np.exp(np.minimum(lo, hi)),
            np.exp(np.maximum(lo, hi)),
            color=col,
            alpha=0.15,
            label=f"{solver}: exponent ± 2u",
        )
    try:  # the fit of these points alone, as a check that the plotted points are the fitted ones
        f = fit_power_law(x[ok], y[ok])
        if abs(f.value - p) > max(1e-6, 1e-3 * abs(p)):
            ax.plot([], [], " ", label=f"{solver}: these points alone fit {f.value:.3g}")
    except FitRefused:
        pass


def _paper_slope(ax, x: np.ndarray, y: np.ndarray, p: float) -> None:
    ok = (x > 0) & (y > 0)
    if ok.sum() < 1:
        return
    lx, ly = np.log(x[ok]), np.log(y[ok])
    xx = np.linspace(lx.min(), lx.max(), 30)
    ax.plot(
        np.exp(xx),
        np.exp(ly.mean() + p * (xx - lx.mean())),
        color="k",
        ls="--",
        lw=1,
        label=f"paper: exponent {p:.4g}",
    )


def _ladder(ax, r: pd.Series, st: dict, u2: float) -> None:
    """A single-scene claim: its number on each ladder level (claims.csv ``level_values``)."""
    try:
        vals = json.loads(r.level_values) if isinstance(r.level_values, str) else []
        levels = json.loads(r.levels) if isinstance(r.levels, str) else []
    except ValueError:
        vals, levels = [], []
    if not vals or len(vals) != len(levels):
        return
    from solvers.api import Resolution

    c = by_id(r.claim)
    L = claim_scenes(c, str(r.tier) if isinstance(r.get("tier"), str) and r.tier else "ci")[0].L
    n = [
        Resolution(str(r.tier) if isinstance(r.get("tier"), str) and r.tier else "ci", int(lv)).n_triangles(L)
        for lv in levels
    ]
    ax.plot(n, vals, marker=st["marker"], ls=st["ls"], color=st["color"], label=f"{r.solver}: ladder")
    if math.isfinite(u2):
        ax.errorbar(
            [n[-1]],
            [vals[-1]],
            yerr=[u2],
            color=st["color"],
            capsize=4,
            lw=2,
            label=f"{r.solver}: finest ± 2u",
        )
