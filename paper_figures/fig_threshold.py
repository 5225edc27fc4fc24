"""Part I's threshold: ε_c(L̃) from both solvers with ladder error bars, and the buckling mode at the
default L̃ (Part II Fig. 9)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from repro.plan import SMALL_STRAIN_FACTOR
from repro.results import Store
from repro.scenes import EPS_C_PAPER, SCENE_SETS
from repro.studies import DEFAULT_SCENE as _D

from ._common import default_rows, errorbar, finest_level_error, logscale, pyplot, save, scene_rows

__all__ = ["main", "CAPTION", "CLAIMS"]

CAPTION = (
    f"Buckling threshold: ε_c against L̃ (ν = {_D.nu:g}; finest converged level, error bars: its "
    f"discretization error from the ladder; dashed: the paper's ε_c ≈ {EPS_C_PAPER:g}) at T̃ = {_D.T:g} "
    f"and for the small-strain twin (T̃ × {SMALL_STRAIN_FACTOR:g}), and the first mode at L̃ = {_D.L:g} "
    "along the midline and across the width at its peak."
)
CLAIMS = (
    "threshold_eps_c",
    "threshold_length_independent",
    "threshold_wavelength",
    "threshold_mode_localized",
)


def main(results: Store, out: Path) -> Path | None:
    """Draw the figure into ``out``; None when no buckling row is stored."""
    obs = results.observations()
    if obs.empty or "eps_c" not in obs:
        return None
    scenes = SCENE_SETS["buckling_L_sweep"].scenes(results.tier)
    series = []
    for scale, tag in ((1.0, f"T̃ = {_D.T:g}"), (SMALL_STRAIN_FACTOR, "small-strain twin")):
        per_solver: dict[str, list[tuple[float, float, float]]] = {}
        for sc in scenes:
            rows = scene_rows(obs, sc.replace(T=sc.T * scale))
            if rows.empty:
                continue
            for solver, g in rows.groupby("solver"):
                top = g.sort_values("level").iloc[-1]
                u = finest_level_error(g, "eps_c")
                per_solver.setdefault(solver, []).append((sc.L, float(top.eps_c), u))
        series += [(tag, s, np.array(v)) for s, v in per_solver.items()]
    modes = default_rows(results, "buckling")
    if not series and modes.empty:
        return None
    plt = pyplot()
    fig, (a1, a2, a3) = plt.subplots(1, 3, figsize=(15, 4))
    for tag, solver, v in series:
        kw = {} if tag.startswith("T̃") else {"mfc": "none"}
        errorbar(a1, v[:, 0], v[:, 1], v[:, 2], solver, f"{solver}, {tag}", **kw)
    a1.axhline(EPS_C_PAPER, ls="--", color="gray", label="paper ε_c")
    a1.set_xlabel("L̃")
    a1.set_ylabel("ε_c")
    logscale(a1, "x")
    a1.legend(fontsize=7)
    for _, r in modes.iterrows():
        p = results.profiles(r.key)
        if p:
            a2.plot(p["mode_x"], p["mode_centerline"], label=r.solver)
            a3.plot(p["mode_y"], p["mode_transverse"], label=r.solver)
    a2.set_xlabel("x / W")
    a2.set_ylabel("ζ₁ (row of its maximum)")
    a3.set_xlabel("y / W")
    a3.set_ylabel("ζ₁(x_peak, y)")
    a2.legend()
    return save(fig, out, "threshold.png")
