"""Shared helpers of the figure modules: select stored rows by scene, attach ladder error bars, open and
save a matplotlib figure (imported lazily: matplotlib is the optional extra ``figures``).

Error bars: the discretization error u_disc of a value on its finest converged level is the grid
convergence index of its ladder (``repro.fit.ladder_error`` over the three finest stored levels; over two
it is 1.25·|f_fine − f_prev|, no order assumed).  A scene stored on one level only has no error bar.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any, Iterable

import numpy as np
import pandas as pd

from repro.fit import ladder_error
from repro.results import UNDER_RESOLVED, Store, atomic_write_bytes
from repro.scenes import EPS_C_PAPER as EPS_C
from repro.scenes import SCENE_SETS
from repro.states import reference_scene, spec
from repro.studies import select_scene
from solvers.api import Scene

__all__ = [
    "default_scene",
    "scene_rows",
    "finest_rows",
    "default_rows",
    "finest_level_error",
    "sweep_table",
    "pyplot",
    "save",
    "solver_style",
    "errorbar",
    "reference_values",
    "guide",
    "logscale",
    "legend_or_note",
    "EPS_C",
]

# NOTE: ε is shown as ε/ε_c with the paper's ε_c (``EPS_C``, repro.scenes), as the paper's figures do.


def default_scene(state: str, tier: str) -> Scene:
    """The default scene of a state on ``tier`` (``repro.states``: ``StateSpec.default_scene``; for the
    wrinkled state the tier's base of the wrinkled sweeps, whose ε depends on the tier)."""
    return spec(state).default_scene(tier)


def scene_rows(obs: pd.DataFrame, scene: Scene) -> pd.DataFrame:
    """Rows of one scene that are data (status ok and converged), every solver and level.

    NOTE: a solve that did not converge (or failed, or is under-resolved) is never drawn as a point: its
    claims are INCONCLUSIVE for that reason (``repro.evaluate``), and a figure must not show it as data."""
    if obs.empty or "state" not in obs:
        return obs.iloc[0:0]
    sel = select_scene(obs, scene)
    ok = sel.status == "ok"
    if "converged" in sel:
        ok &= sel.converged.map(lambda v: str(v).lower() in ("true", "1", "1.0"))
    return sel[ok]


def finest_rows(rows: pd.DataFrame) -> pd.DataFrame:
    """The finest level of each solver."""
    if rows.empty:
        return rows
    return rows.sort_values("level").groupby("solver").tail(1)


def default_rows(store: Store, state: str) -> pd.DataFrame:
    """Finest converged row per solver of the state's default scene."""
    return finest_rows(scene_rows(store.observations(), default_scene(state, store.tier)))


def finest_level_error(rows: pd.DataFrame, name: str) -> float:
    """u_disc of ``name`` on the finest level of ``rows`` (one solver, one scene), by the claims' rule
    ``repro.fit.ladder_error`` over the three finest stored levels (GCI; only the two finest, 1.25·|Δ|,
    when a coarser one is stored as under-resolved); NaN with a single level or a non-finite value."""
    if name not in rows:
        return math.nan
    top = rows.sort_values("level").tail(3)
    vals = [float(v) for v in top[name]]
    if len(vals) < 2:
        return math.nan
    unresolved = "status" in top and bool((top["status"].iloc[:-1] == UNDER_RESOLVED).any())
    err, _, _ = ladder_error(vals, unresolved)
    return err if math.isfinite(err) else math.nan


def sweep_table(store: Store, set_name: str, names: Iterable[str]) -> pd.DataFrame:
    """One row per solver × scene of scene set ``set_name`` on the store's tier: its sweep parameter
    (column ``x``), the finest converged level, each observable in ``names`` with its ladder error
    (column ``<name>_u``), the row key (for its profiles) and the ``Scene``.  Empty when nothing is stored."""
    ss = SCENE_SETS[set_name]
    obs = store.observations()
    out: list[dict[str, Any]] = []
    for sc in ss.scenes(store.tier):
        rows = scene_rows(obs, sc)
        if rows.empty:
            continue
        for solver, g in rows.groupby("solver"):
            top = g.sort_values("level").iloc[-1]
            rec: dict[str, Any] = {
                "solver": solver,
                "x": float(getattr(sc, ss.parameter)) if ss.parameter else math.nan,
                "level": int(top.level),
                "key": top.key,
                "T": float(sc.T),
                "eps": float(sc.eps),
                "L": float(sc.L),
                "n_triangles": int(top.n_triangles),
                "scene": sc,
            }
            for n in names:
                rec[n] = float(top[n]) if n in top and top[n] is not None else math.nan
                rec[n + "_u"] = finest_level_error(g, n)
            out.append(rec)
    return pd.DataFrame(out)


_STYLES = {"fem": dict(marker="o", ls="-", color="C0"), "dmesh": dict(marker="s", ls="--", color="C1")}


def solver_style(solver: str) -> dict[str, Any]:
    """Marker, line style and colour of a solver (the same in every figure)."""
    return dict(_STYLES.get(solver, dict(marker="^", ls=":", color="C2")))


def pyplot():
    """matplotlib.pyplot on the non-interactive Agg backend (raises ImportError without the extra)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def save(fig, out: Path, name: str) -> Path:
    """Save ``fig`` as ``out/name`` (PNG, 110 dpi) and close it.  Written atomically (rendered in
    memory, then ``atomic_write_bytes``): a full disk or a kill leaves the old figure or none, never a
    truncated one."""
    import io
    import warnings

    import matplotlib.pyplot as plt

    out.mkdir(parents=True, exist_ok=True)
    path = out / name
    try:
        with warnings.catch_warnings():  # a layout it cannot satisfy is drawn as it is, not an error
            warnings.simplefilter("ignore", UserWarning)
            fig.tight_layout()
        buf = io.BytesIO()
        fig.savefig(buf, format=Path(name).suffix.lstrip(".") or "png", dpi=110, bbox_inches="tight")
    finally:
        plt.close(fig)
    atomic_write_bytes(path, buf.getvalue())
    return path


def errorbar(ax, x: np.ndarray, y: np.ndarray, u: np.ndarray, solver: str, label: str, **kw: Any) -> None:
    """Points with their ladder error bars (NaN error: no bar) in the solver's style."""
    st = solver_style(solver)
    st.update(kw)
    u = np.where(np.isfinite(u), u, 0.0)
    ax.errorbar(x, y, yerr=u, capsize=3, label=label, **st)


def reference_values(
    store: Store, scene: Scene, state: str, name: str
) -> dict[str, tuple[float, float, str]]:
    """Per solver: ``name`` of ``scene`` in the reference ``state`` (``repro.states.reference_scene``: ε = 0
    for planar and tension field, the default start; as ``repro.plan.reference_scenes``) on its finest
    level, its ladder error, its key."""
    ref = reference_scene(scene, state)
    rows = scene_rows(store.observations(), ref)
    out: dict[str, tuple[float, float, str]] = {}
    if rows.empty:
        return out
    for solver, g in rows.groupby("solver"):
        top = g.sort_values("level").iloc[-1]
        if name in top:
            out[solver] = (float(top[name]), finest_level_error(g, name), str(top.key))
    return out


def guide(ax, x: np.ndarray, y: np.ndarray, p: float, label: str, **kw: Any) -> None:
    """The power law ∝ x^p through the geometric mean of the positive points (x, y): a slope guide."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    ok = (x > 0) & (y > 0) & np.isfinite(x) & np.isfinite(y)
    if ok.sum() < 1:
        return
    lx, ly = np.log(x[ok]).mean(), np.log(y[ok]).mean()
    xs = np.geomspace(x[ok].min(), x[ok].max(), 20)
    ax.plot(
        xs,
        np.exp(ly + p * (np.log(xs) - lx)),
        color=kw.pop("color", "k"),
        ls=kw.pop("ls", ":"),
        label=label,
        **kw,
    )


def logscale(ax, axis: str = "x") -> None:
    """A log axis labelled in plain numbers at 1…9, 1-2-3-5, 1-2-5 or 1 × 10ᵏ, as its range allows
    (matplotlib's default labels the minor ticks of a short range in overlapping scientific notation)."""
    import math

    from matplotlib import ticker

    getattr(ax, f"set_{axis}scale")("log")
    lo, hi = ax.get_xlim() if axis == "x" else ax.get_ylim()
    decades = math.log10(hi / lo) if lo > 0 and hi > lo else 1.0
    subs: tuple[float, ...] = (1.0,)
    for span, s in ((0.4, tuple(range(1, 10))), (1.3, (1, 2, 3, 5)), (2.5, (1, 2, 5))):
        if decades < span:
            subs = tuple(float(v) for v in s)
            break
    a = ax.xaxis if axis == "x" else ax.yaxis
    a.set_major_locator(ticker.LogLocator(base=10.0, subs=subs))
    a.set_major_formatter(ticker.FuncFormatter(lambda v, _: f"{v:.3g}"))
    a.set_minor_formatter(ticker.NullFormatter())


def legend_or_note(ax, missing: str, fontsize: int = 7) -> None:
    """The panel's legend, or, where nothing was drawn, a line saying which rows are missing (a blank
    panel reads as a bug)."""
    if ax.has_data():
        ax.legend(fontsize=fontsize)
    else:
        ax.text(0.5, 0.5, f"not stored:\n{missing}", transform=ax.transAxes, ha="center", va="center",
                color="0.4")
        ax.set_xticks([])
        ax.set_yticks([])
