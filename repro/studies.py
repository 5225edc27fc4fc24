"""Studies of the stored observations that the report shows: the resolution study, the geometric
nonlinearity of the Green–Lagrange solver, the two routes' tension-field and wrinkled cross-checks, and
the branch study of the wrinkled state.  Analysis lives here; ``repro.report`` only renders.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pandas as pd

from repro import verdict as V
from repro.branches import BRANCH_LEVEL, study_scenes
from repro.results import SCENE_COLUMNS, UNDER_RESOLVED
from repro.fit import ladder_error, richardson
from repro.states import PLANAR, TENSION_FIELD, WRINKLED, spec
from solvers.api import Scene

__all__ = ["DEFAULT_SCENE", "select_scene", "resolution_study", "gl_departure", "tft_cross_check",
           "wrinkled_cross_check", "with_energy_over_tft", "branch_rows", "branch_summary", "branch_minima",
           "BranchMinima", "BRANCH_COLUMNS", "CONVERGED_REL", "FVK_T_POWER", "as_small_strain_twin",
           "time_to"]

#: The catalogue's default scene (L̃ = 8, ν = 0.4, T̃ = 0.01, clamped, load control); a study picks its
#: state by ``replace``.
DEFAULT_SCENE = Scene()


def select_scene(obs: pd.DataFrame, scene: Scene) -> pd.DataFrame:
    """The rows of one scene (every scene column that the table has, except n_modes and seed)."""
    mask = np.ones(len(obs), dtype=bool)
    for k in SCENE_COLUMNS:
        if k in ("n_modes", "seed") or k not in obs:
            continue
        v = getattr(scene, k)
        col = obs[k]
        mask &= ((col == v).to_numpy() if isinstance(v, str)
                 else np.isclose(col.astype(float), v, rtol=1e-12, atol=0))
    return obs[mask]


def resolution_study(obs: pd.DataFrame, state: str = PLANAR.name,
                     names: tuple[str, ...] = ("x_star_mid", "x_max_mid", "peak_compression_mid"),
                     scene: Scene | None = None) -> pd.DataFrame:
    """Per solver and observable of one scene (default: the state's ``StateSpec.default_scene``): values on
    the ladder, observed order, error.  Wrinkled levels that do not resolve λ are shown (their 2λ/h is one
    of the wrinkled ``names``); as in the claims, the error is then |finest − next| without an order."""
    if obs.empty:
        return pd.DataFrame()
    sel = select_scene(obs, scene or spec(state).default_scene(None))
    sel = sel[sel.status.isin(["ok", UNDER_RESOLVED])]
    rows = []
    for solver, g in sel.groupby("solver"):
        g = g.sort_values("level")
        unresolved = bool((g.status.iloc[:-1] == UNDER_RESOLVED).any())
        for name in names:
            if name not in g or len(g) < 2:
                continue
            vals = [float(v) for v in g[name]]
            err, order, extrap = ladder_error(vals, unresolved)
            rows.append({"solver": solver, "observable": name,
                         "triangles": " → ".join(str(int(n)) for n in g.n_triangles),
                         "values": " → ".join(f"{v:.6g}" for v in vals),
                         "observed order": (f"{order:.2f}" if math.isfinite(order)
                                            else "none (a coarse level under-resolved)" if unresolved
                                            else "not monotone"),
                         "est. error of finest": f"{err:.2g}", "extrapolated": f"{extrap:.6g}",
                         "wall time [s]": " / ".join(f"{t:.2f}" for t in g.wall_time)})
    return pd.DataFrame(rows)


def gl_departure(obs: pd.DataFrame, names: tuple[str, ...] = ("peak_compression_mid", "x_star_mid",
                 "delta_center_over_nuT", "U_over_T2")) -> pd.DataFrame:
    """Planar observables against T̃ per solver on the finest stored level, and their relative departure
    from the smallest T̃: zero for the linear fem, O(T̃) for the Green–Lagrange dmesh (measured, not
    absorbed into any tolerance)."""
    if obs.empty:
        return pd.DataFrame()
    sel = obs[(obs.state == PLANAR.name) & (obs.L == DEFAULT_SCENE.L) & (obs.nu == DEFAULT_SCENE.nu)
              & (obs.status == "ok")]
    rows = []
    for solver, g in sel.groupby("solver"):
        g = g[g.level == g.level.max()].sort_values("T")
        if g["T"].nunique() < 2:
            continue
        base = g.iloc[0]
        for _, r in g.iterrows():
            row = {"solver": solver, "T̃": f"{r['T']:g}", "level": int(r.level)}
            for n in (n for n in names if n in g):  # a store of older code may lack one
                rel = (r[n] - base[n]) / abs(base[n]) if base[n] else math.nan
                row[n] = f"{r[n]:.6g} ({rel:+.2e})"
            rows.append(row)
    return pd.DataFrame(rows)


#: Relative discretization error below which an observable counts as mesh-converged (App. A's criterion).
CONVERGED_REL = 1e-3
TFT_CROSS = (("x*_TFT (x_star_mid)", "x_star_mid"),
             ("(U_plane − U_TFT)/|U_plane|", "energy_gain_fraction"),
             ("U_TFT / T̃²", "U_over_T2"),
             ("Δ̃_TFT(0)", "delta_center"))


def tft_cross_check(obs: pd.DataFrame) -> pd.DataFrame:
    """x*_TFT, U_TFT and Δ̃_TFT(0) of the default scene from both routes, with error bars and agreement.

    Per solver: the value on its finest converged ladder level ± the grid-convergence-index error of the
    three finest (``fit.richardson``); "converged" iff that error is ≤ ``CONVERGED_REL`` of the value.
    Agreement: ``verdict.agree`` (|v₁ − v₂| ≤ 2·√(u₁² + u₂²) + floor).  NOTE: U_TFT/T̃² is compared raw, so
    dmesh's Green–Lagrange O(T̃) departure enters it (see the geometric-nonlinearity table); the energy
    gain fraction is a ratio on the same mesh and largely cancels it.
    """
    if obs.empty or "energy_gain_fraction" not in obs:
        return pd.DataFrame()
    sel = select_scene(obs, TENSION_FIELD.default_scene(None))
    sel = sel[(sel.status == "ok") & (sel.converged.astype(bool))].copy()
    if sel.empty:
        return pd.DataFrame()
    est: dict[tuple[str, str], tuple[float, float, str]] = {}
    for solver, g in sel.groupby("solver"):
        g = g.sort_values("level").tail(3)
        for _, name in TFT_CROSS:
            if name not in g:
                continue
            vals = [float(v) for v in g[name]]
            err, order, _ = richardson(vals)
            v = vals[-1]
            rel = err / abs(v) if v else math.inf
            conv = "converged" if rel <= CONVERGED_REL else f"not converged (rel. err {rel:.1e})"
            levels = "/".join(str(int(lv)) for lv in g.level)
            p_txt = f"{order:.2f}" if math.isfinite(order) else "n/a"
            est[(solver, name)] = (v, err, f"{v:.6g} ± {err:.2g} ({conv}; levels {levels}, order {p_txt})")
    solvers = sorted(sel.solver.unique())
    rows = []
    for label, name in TFT_CROSS:
        row = {"observable": label}
        for s_ in solvers:
            row[s_] = est[(s_, name)][2] if (s_, name) in est else "—"
        if len(solvers) == 2 and all((s_, name) in est for s_ in solvers):
            (v1, u1, _), (v2, u2, _) = est[(solvers[0], name)], est[(solvers[1], name)]
            ok = V.agree(v1, u1, v2, u2)
            row["agreement"] = (f"{'agree' if ok else 'DISAGREE'}: |Δ| = {abs(v1 - v2):.2g} "
                                f"{'≤' if ok else '>'} 2·√(u₁²+u₂²) = {2 * V.combine(u1, u2):.2g}")
        rows.append(row)
    return pd.DataFrame(rows)


WRINKLED_CROSS = (("λ (wrinkle_wavelength)", "wrinkle_wavelength"),
                  ("A (wrinkle_amplitude)", "wrinkle_amplitude"),
                  ("U − U_plane (−energy_gain)", "energy_gain"),
                  ("peak compression (peak_compression_mid)", "peak_compression_mid"),
                  ("U − U_TFT (U_minus_tft)", "U_minus_tft"))
#: Scene columns that pair a wrinkled row with the tension-field row of the same solver and level.
TFT_PAIR = ("solver", "L", "nu", "T", "loading", "clamp", "level")
#: The power p of T̃ with which each observable of the wrinkled cross-check (and the energies it pairs)
#: scales at fixed ε in the FvK model (Part II, Sec. II: with B = ε T̃ W² the FvK equations are
#: homogeneous, u ∝ T̃, ζ ∝ √T̃, σ ∝ T̃, U ∝ T̃²; λ and σ/T̃ do not change).
FVK_T_POWER = {"wrinkle_wavelength": 0.0, "wrinkle_amplitude": 0.5, "energy_gain": 2.0,
               "peak_compression_mid": 0.0, "U": 2.0, "U_plane": 2.0}


def as_small_strain_twin(rows: pd.DataFrame, T: float, factor: float) -> pd.DataFrame:
    """Rows solved at T̃′ = factor·T̃ restated at T̃ by FvK homogeneity (``FVK_T_POWER``): the small-strain
    limit of a Green–Lagrange solver (its departure from FvK is O(T̃′)), comparable with a small-strain
    solver at T̃ — the agreement rule of ``repro.agreement`` (there extrapolated linearly from T̃ and T̃′;
    here T̃′ alone, which leaves O(factor·T̃) of the departure).  Only the rows at T̃′ are returned, with
    T = T̃ and ``T_solved`` = T̃′; columns not in ``FVK_T_POWER`` are kept as they are, except U_minus_tft,
    which ``with_energy_over_tft`` recomputes from the restated energies."""
    Tp = factor * T
    out = rows[np.isclose(rows["T"].astype(float), Tp, rtol=1e-9, atol=0.0)].copy()
    for name, power in FVK_T_POWER.items():
        if name in out and power:
            out[name] = out[name].astype(float) * (T / Tp) ** power
    out["T_solved"] = out["T"]
    out["T"] = T
    return out.drop(columns=["U_minus_tft"], errors="ignore")


def with_energy_over_tft(obs: pd.DataFrame) -> pd.DataFrame:
    """The wrinkled rows with ``U_minus_tft`` = U − U_TFT: the tension-field row of the same solver, L̃,
    ν, T̃, loading, clamp and level (each state on its solve's own mesh of that level, the rule of the
    claim ``wrinkle_subdominant_energy``); NaN where no such row is stored."""
    wr = obs[obs.state == WRINKLED.name].copy()
    tft = obs[(obs.state == TENSION_FIELD.name) & (obs.status == "ok")]
    keys = [k for k in TFT_PAIR if k in wr and k in tft]
    if wr.empty or tft.empty or "U" not in tft or "level" not in keys:
        wr["U_minus_tft"] = math.nan
        return wr
    ref = tft[keys + ["U"]].drop_duplicates(keys).rename(columns={"U": "_U_tft"})
    wr = wr.merge(ref, on=keys, how="left")
    wr["U_minus_tft"] = wr["U"].astype(float) - wr["_U_tft"].astype(float)
    return wr.drop(columns="_U_tft")


def wrinkled_cross_check(obs: pd.DataFrame) -> pd.DataFrame:
    """λ, A, the energy gain and the peak compression of every wrinkled scene both solvers solved on
    the default start: per solver the finest level ± its GCI error (``fit.richardson`` over the last
    three stored levels; as in the claims, only the finest two, without an order, when a coarser one
    does not resolve λ), and ``verdict.agree``.  A solver whose finest level is not converged is shown
    but not judged; one whose finest level is under-resolved is judged, and the agreement says that its
    error bar is then a two-level estimate short of the 1 % mesh, not a claim-grade one.
    U − U_TFT (``with_energy_over_tft``) is compared where both solvers' tension-field rows are stored.
    """
    if obs.empty or "state" not in obs:
        return pd.DataFrame()
    sel = with_energy_over_tft(obs)
    sel = sel[sel.status.isin(["ok", UNDER_RESOLVED])]
    if "start" in sel:
        sel = sel[sel.start == "default"]
    if sel.empty or sel.solver.nunique() < 2:
        return pd.DataFrame()
    rows = []
    for (L, T, eps), g in sel.groupby(["L", "T", "eps"]):
        if g.solver.nunique() < 2:
            continue
        for label, name in WRINKLED_CROSS:
            if name not in g or g.dropna(subset=[name]).solver.nunique() < 2:
                continue
            row = {"scene": f"L̃={L:g} T̃={T:g} ε/ε_c={eps / 1e-6:.3g}", "observable": label}
            est: dict[str, tuple[float, float] | None] = {}
            unresolved = []
            for solver, h in g.groupby("solver"):
                if name == "U_minus_tft":  # only the levels with a tension-field row
                    h = h[h[name].notna()]
                h = h.sort_values("level").tail(3)
                vals = [float(v) for v in h[name]]
                err, _, _ = ladder_error(vals, bool((h.status.iloc[:-1] == UNDER_RESOLVED).any()))
                levels = "/".join(str(int(v)) for v in h.level)
                fin = h.iloc[-1]
                if not bool(fin.get("converged", True)):
                    est[solver] = None
                    row[solver] = f"{vals[-1]:.5g}, not converged on its finest level (levels {levels})"
                    continue
                est[solver] = (vals[-1], err)
                row[solver] = f"{vals[-1]:.5g} ± {err:.2g} (levels {levels})"
                if fin.status == UNDER_RESOLVED:
                    unresolved.append(solver)
                    rows_h = float(fin.get("rows_per_wavelength", math.nan))
                    row[solver] += f", under-resolved: 2λ/h = {rows_h:.3g}"
            judged = [(s_, e) for s_, e in est.items() if e is not None]
            if len(judged) < 2:
                row["agreement"] = ("not judged: " + ", ".join(s_ for s_, e in est.items() if e is None)
                                    + " not converged on its finest level")
            else:
                (_, (v1, u1)), (_, (v2, u2)) = judged[:2]
                ok = V.agree(v1, u1, v2, u2)
                row["agreement"] = f"{'agree' if ok else 'DISAGREE'}: |Δ| = {abs(v1 - v2):.2g}"
                if unresolved:
                    row["agreement"] += (f" (indicative: {', '.join(unresolved)} under-resolved on its "
                                         "finest level, its error bar a two-level estimate)")
            rows.append(row)
    return pd.DataFrame(rows)


#: Columns of the branch study's rows (observation column → shown name).
BRANCH_COLUMNS = {"U": "U", "wrinkle_wavelength": "λ", "wrinkle_count": "zero crossings",
                  "cert_certified": "certified", "cert_n_negative": "negative eigenvalues",
                  "rows_per_wavelength": "2λ/h"}


def _study_rows(obs: pd.DataFrame, tier: str, solver: str, eps: float) -> tuple[pd.DataFrame, pd.DataFrame]:
    """(rows of every start at the study's level, default-start rows at every level) of one ε."""
    from solvers import get_solver

    sc = [s for s in study_scenes(tier) if math.isclose(s.eps, eps, rel_tol=1e-12)][0]
    mine = obs[(obs.solver == solver) & (obs.state == "wrinkled")]
    sel = mine
    for k in ("L", "nu", "T", "eps"):
        sel = sel[np.isclose(sel[k].astype(float), getattr(sc, k), rtol=1e-12, atol=0)]
    level = BRANCH_LEVEL + get_solver(solver).ladder_shift.get("wrinkled", 0)
    return sel[sel.level == level], sel[sel.start == "default"]


def branch_rows(obs: pd.DataFrame, tier: str, solvers: tuple[str, ...] | list[str]) -> pd.DataFrame:
    """Every start of the branch study (``repro.branches``) that is stored: per solver and ε, its energy,
    λ, wrinkle count, certificate and 2λ/h, the lowest energy first."""
    if obs.empty or not {"state", "start", "U", "level"} <= set(obs.columns):
        return pd.DataFrame()  # no wrinkled rows stored (their U is the ranking)
    out = []
    for solver in solvers:
        for sc in study_scenes(tier):
            rows, _ = _study_rows(obs, tier, solver, sc.eps)
            rows = rows[rows.status.isin(["ok", UNDER_RESOLVED])]
            if rows.empty:
                continue
            t = rows[["solver", "eps", "level", "start", "status",
                      *[c for c in BRANCH_COLUMNS if c in rows]]].copy()
            out.append(t.sort_values("U"))
    if not out:
        return pd.DataFrame()
    t = pd.concat(out, ignore_index=True).rename(columns=BRANCH_COLUMNS)
    t["eps"] = t["eps"].map(lambda e: f"{e / 1e-6:.3g} ε_c")
    return t


#: Observation columns the branch study's minima are told apart and ranked by (wrinkled rows only).
_MINIMA_COLUMNS = ("U", "wrinkle_wavelength", "wrinkle_count", "level")


@dataclass(frozen=True)
class BranchMinima:
    """The distinct minima the branch study found for one solver and ε (one row per minimum: its
    lowest-energy start, lowest energy first), the default path's row, and u_disc(U)."""

    minima: pd.DataFrame
    default: pd.Series
    u_disc: float
    starts: int

    @property
    def lowest(self) -> pd.Series:
        return self.minima.iloc[0]

    @property
    def default_is_lowest(self) -> bool:
        """The default path reached the lowest-energy minimum."""
        low, d = self.lowest, self.default
        return str(low.start) == "default" or math.isclose(float(low.U), float(d.U), rel_tol=1e-12)

    @property
    def default_is_near_lowest(self) -> bool:
        """The default path's energy is within u_disc(U) of the lowest minimum's: on this mesh the two
        cannot be told apart, and ``spread`` covers the difference."""
        gap = float(self.default.U) - float(self.lowest.U)
        return self.default_is_lowest or (math.isfinite(self.u_disc) and gap <= self.u_disc)

    def near_degenerate(self) -> pd.DataFrame:
        """The minima whose energy is within u_disc(U) of the lowest (none beside it without u_disc)."""
        U = self.minima.U.astype(float)
        if not math.isfinite(self.u_disc):
            return self.minima[:1]
        return self.minima[U - float(self.lowest.U) <= self.u_disc]

    def spread(self, observable: str) -> float:
        """max − min of ``observable`` over the near-degenerate minima: what a branch choice cannot
        resolve on this mesh (0 with one such minimum; NaN where the observable is not stored)."""
        near = self.near_degenerate()
        if observable not in near:
            return math.nan
        v = near[observable].astype(float)
        return float(v.max() - v.min()) if len(near) > 1 else 0.0


def branch_minima(obs: pd.DataFrame, tier: str, solver: str, eps: float) -> BranchMinima | None:
    """The branch study's minima of one solver at one ε of ``repro.branches.study_scenes`` (None
    without a stored default solve and at least one other start).  Minima are told apart by
    wrinkle count and λ to three digits; u_disc(U) = |U(level) − U(level + 1)| of the default path (the
    claims' ladder)."""
    if obs.empty or not {"start", "state", *_MINIMA_COLUMNS} <= set(obs.columns):
        return None  # a store without wrinkled rows (e.g. `run -k threshold`) has no branch study
    rows, ladder = _study_rows(obs, tier, solver, eps)
    rows = rows[rows.status.isin(["ok", UNDER_RESOLVED]) & np.isfinite(rows.U.astype(float))]
    default = rows[rows.start == "default"]
    if rows.empty or default.empty or len(rows) < 2:
        return None
    lam = rows.wrinkle_wavelength.astype(float)
    key = [(int(c), f"{v:.3g}") for c, v in zip(rows.wrinkle_count, lam)]
    minima = rows.assign(_minimum=key).sort_values("U").drop_duplicates("_minimum")
    d = default.iloc[0]
    finer = ladder[ladder.level == int(d.level) + 1]
    u_disc = abs(float(finer.U.iloc[0]) - float(d.U)) if not finer.empty else math.nan
    return BranchMinima(minima, d, u_disc, len(rows))


def branch_summary(obs: pd.DataFrame, tier: str, solvers: tuple[str, ...] | list[str]) -> pd.DataFrame:
    """Per solver and ε of the branch study: the distinct minima found, λ of the default path and of the
    lowest-energy minimum, their energy difference against the energy's discretization error, and the
    spread of λ among the minima closer than that to the lowest — the λ uncertainty a branch choice
    cannot resolve on this mesh (``BranchMinima``; the claims add it, ``repro.evaluate``)."""
    out = []
    for solver in solvers:
        for sc in study_scenes(tier):
            b = branch_minima(obs, tier, solver, sc.eps)
            if b is None:
                continue
            low, d = b.lowest, b.default
            out.append({
                "solver": solver, "eps": f"{sc.eps / 1e-6:.3g} ε_c", "starts": b.starts,
                "distinct minima": len(b.minima),
                "λ default path": float(d.wrinkle_wavelength), "λ lowest": float(low.wrinkle_wavelength),
                "lowest from": str(low.start),
                "U default − U lowest": float(d.U) - float(low.U), "u_disc(U)": b.u_disc,
                "λ spread within u_disc": b.spread("wrinkle_wavelength"),
                "default path is lowest": "yes" if b.default_is_lowest else "NO",
            })
    return pd.DataFrame(out)


# ---- work–precision (rows of ``repro.workprecision``, table ``work_precision``) --------------------------

def _not_measurable(g: pd.DataFrame) -> str | None:
    """Why no error of the series ``g`` is measurable, or None."""
    if "reference_kind" not in g or not (g.reference_kind == "none").all():
        return None
    fin = g.sort_values("level").iloc[-1]
    rows = float(fin.get("rows_per_wavelength", math.nan))
    return ("not measurable: its finest level is under-resolved"
            + (f" (2λ/h = {rows:.3g} rows per wavelength)" if math.isfinite(rows) else ""))


def time_to(df: pd.DataFrame, target: float) -> pd.DataFrame:
    """Per solver × state × observable: the least wall time whose relative error is ≤ ``target``."""
    out = []
    for (s, st, ob), g in df.groupby(["solver", "state", "observable"]):
        col = f"time to {target:g}"
        why = _not_measurable(g)
        if why:
            out.append({"solver": s, "state": st, "observable": ob, col: why})
            continue
        # an error of exactly 0 is the reference compared with itself (order not measurable): no evidence
        ok = g[(g.rel_error <= target) & (g.rel_error > 0)]
        finest = g.level.max()
        kind = "finest" if "reference_kind" in g and (g.reference_kind == "finest").any() else "richardson"
        against = (" (against the finest level, no order: a coarser level under-resolved)"
                   if kind == "finest" else "")
        if ok.empty:
            out.append({"solver": s, "state": st, "observable": ob, col: "not reached" + against})
            continue
        best = ok.sort_values("wall_time").iloc[0]
        note = (" (finest levels: error estimated from the extrapolation itself)"
                if best.level >= finest - 1 and kind == "richardson" else against)
        out.append({"solver": s, "state": st, "observable": ob,
                    col: f"{best.wall_time:.2f} s at {int(best.n_triangles)} triangles{note}"})
    return pd.DataFrame(out)
