"""Wrinkled state: ζ(x, y) over the whole sheet for the tier's default wrinkled scene, per solver, and the
envelope max_y |ζ(x, y)| along the length."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from repro.results import Store

from ._common import EPS_C, default_rows, default_scene, pyplot, save, solver_style

__all__ = ["main", "CAPTION", "CLAIMS"]

CAPTION = (
    "Wrinkled state over the sheet: ζ(x, y)/max|ζ| of the tier's default wrinkled scene (the base of "
    "its T̃ and L̃ sweeps) per solver on its finest converged level, sampled on the figure grid; bottom: the "
    "envelope max_y |ζ(x, y)| along the length."
)
CLAIMS = ("wrinkle_whole_length", "wrinkle_half_width")


def main(results: Store, out: Path) -> Path | None:
    """Draw the figure into ``out``; None when no row of the default wrinkled scene has a ζ grid."""
    rows = default_rows(results, "wrinkled")
    prof = {r.solver: results.profiles(r.key) for _, r in rows.iterrows()}
    prof = {s: p for s, p in prof.items() if "zeta_grid" in p}
    if not prof:
        return None
    sc = default_scene("wrinkled", results.tier)
    plt = pyplot()
    n = len(prof)
    fig, axes = plt.subplots(n + 1, 1, figsize=(11, 2.3 * n + 2.5), squeeze=False)
    for ax, (solver, p) in zip(axes[:-1, 0], prof.items()):
        z = p["zeta_grid"].astype(float)
        top = float(np.abs(z).max()) or 1.0
        im = ax.imshow(
            z.T / top,
            extent=tuple(p["zeta_grid_extent"]),
            origin="lower",
            aspect="auto",
            cmap="RdBu_r",
            vmin=-1,
            vmax=1,
            interpolation="bilinear",
        )
        ax.set_title(f"{solver}: ζ / {top:.3g} W  (L̃ = {sc.L:g}, T̃ = {sc.T:g}, ε/ε_c = {sc.eps / EPS_C:.3g})")
        ax.set_ylabel("y / W")
        fig.colorbar(im, ax=ax, fraction=0.03, pad=0.01)
    ax = axes[-1, 0]
    for solver, p in prof.items():
        if "envelope" in p:
            ax.plot(p["envelope_x"], p["envelope"], color=solver_style(solver)["color"], label=solver)
    ax.set_xlabel("x / W")
    ax.set_ylabel("max_y |ζ| / W")
    ax.legend(fontsize=7)
    return save(fig, out, "wrinkled_sheet.png")
