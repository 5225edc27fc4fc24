"""Wrinkled state, Fig. 4: x*(ε) with the TFT and planar values, and |x*(ε) − x*_TFT| against ε with the
ε^(1/3) line (inset of the paper's figure, here a panel)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from repro.results import Store

from ._common import (
    EPS_C,
    errorbar,
    guide,
    legend_or_note,
    logscale,
    pyplot,
    reference_values,
    save,
    solver_style,
    sweep_table,
)

__all__ = ["main", "CAPTION", "CLAIMS"]

CAPTION = (
    "Wrinkled state (Fig. 4): (A) the extent x*(ε) of the taut zone next to each clamp (σ_yy(s, 0) "
    "changes sign) against ε/ε_c, with x*_TFT (dotted) and x*_plane (dashed) of the same solver on its "
    "finest level; (B) |x*(ε) − x*_TFT| with the paper's ε^(1/3).  Error bars: discretization error from "
    "the ladder (B: of x*(ε) and x*_TFT combined)."
)
CLAIMS = ("wrinkle_xstar_convergence",)


def main(results: Store, out: Path) -> Path | None:
    """Draw the figure into ``out``; None when no wrinkled row of the ε sweep is stored."""
    t = sweep_table(results, "wrinkle_eps_sweep", ("x_star_mid",))
    if t.empty:
        return None
    plt = pyplot()
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 4))
    allres: list[np.ndarray] = []
    for solver, g in t.groupby("solver"):
        g = g.sort_values("x")
        st = solver_style(solver)
        x = g.x.to_numpy() / EPS_C
        errorbar(a1, x, g.x_star_mid, g.x_star_mid_u, solver, f"{solver}: x*(ε)")
        sc0 = g.iloc[0].scene
        tft = reference_values(results, sc0, "tension_field", "x_star_mid").get(solver)
        plane = reference_values(results, sc0, "planar", "x_star_mid").get(solver)
        if plane:
            a1.axhline(plane[0], ls="--", color=st["color"], lw=1, label=f"{solver}: x*_plane")
        if tft:
            a1.axhline(tft[0], ls=":", color=st["color"], lw=1.5, label=f"{solver}: x*_TFT")
            res = np.abs(g.x_star_mid.to_numpy() - tft[0])
            u = np.sqrt(np.nan_to_num(g.x_star_mid_u.to_numpy()) ** 2 + np.nan_to_num(tft[1]) ** 2)
            errorbar(a2, x, res, u, solver, f"{solver}: |x* − x*_TFT|")
            allres.append(np.vstack([x, res]))
    if allres:
        xr = np.hstack(allres)
        guide(a2, xr[0], xr[1], 1 / 3, "paper: ∝ ε^(1/3)")
        logscale(a2, "x")
        logscale(a2, "y")
    logscale(a1, "x")
    for a, missing in ((a1, "x* of the ε sweep"), (a2, "x*_TFT (tension-field rows)")):
        a.set_xlabel("ε / ε_c")
        legend_or_note(a, missing)
    a1.set_ylabel("x* / W")
    a2.set_ylabel("|x* − x*_TFT| / W")
    return save(fig, out, "wrinkled_xstar.png")
