"""Wrinkled state, Fig. 5: U(ε) with U_TFT and U_plane (A), and U(ε) − U_TFT against ε with ε^(1/3) (B)."""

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
    "Wrinkled state (Fig. 5): (A) the energy U(ε) against ε/ε_c, with U_TFT (dotted) and U_plane (dashed; "
    "the planar state on the wrinkled solve's own mesh) of the same solver; (B) the subdominant energy "
    "U(ε) − U_TFT with the paper's ε^(1/3) (heuristic 13/36).  Error bars: discretization error from the "
    "ladder (B: of U(ε) and U_TFT combined)."
)
CLAIMS = ("wrinkle_energy_gain_finite", "wrinkle_subdominant_energy")


def main(results: Store, out: Path) -> Path | None:
    """Draw the figure into ``out``; None when no wrinkled row of the ε sweep is stored."""
    t = sweep_table(results, "wrinkle_eps_sweep", ("U", "U_plane"))
    if t.empty:
        return None
    plt = pyplot()
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 4))
    allres: list[np.ndarray] = []
    for solver, g in t.groupby("solver"):
        g = g.sort_values("x")
        st = solver_style(solver)
        x = g.x.to_numpy() / EPS_C
        errorbar(a1, x, g.U, g.U_u, solver, f"{solver}: U(ε)")
        if np.isfinite(g.U_plane).any():
            a1.plot(x, g.U_plane, ls="--", color=st["color"], lw=1, label=f"{solver}: U_plane (same mesh)")
        tft = reference_values(results, g.iloc[0].scene, "tension_field", "U").get(solver)
        if tft:
            a1.axhline(tft[0], ls=":", color=st["color"], lw=1.5, label=f"{solver}: U_TFT")
            res = g.U.to_numpy() - tft[0]
            u = np.sqrt(np.nan_to_num(g.U_u.to_numpy()) ** 2 + np.nan_to_num(tft[1]) ** 2)
            ok = res > 0  # a log axis: a non-positive difference is drawn nowhere, and says so below
            errorbar(
                a2,
                x[ok],
                res[ok],
                u[ok],
                solver,
                f"{solver}: U − U_TFT" + ("" if ok.all() else f" ({(~ok).sum()} points ≤ 0)"),
            )
            allres.append(np.vstack([x[ok], res[ok]]))
    if allres:
        xr = np.hstack(allres)
        guide(a2, xr[0], xr[1], 1 / 3, "paper: ∝ ε^(1/3)")
        logscale(a2, "y")
    for a, missing in ((a1, "U of the ε sweep"), (a2, "U_TFT (tension-field rows)")):
        logscale(a, "x")
        a.set_xlabel("ε / ε_c")
        legend_or_note(a, missing)
    a1.set_ylabel("U  [Y W²]")
    a2.set_ylabel("U − U_TFT  [Y W²]")
    return save(fig, out, "wrinkled_energy.png")
