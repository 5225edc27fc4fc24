"""Planar σ_yy(s, 0)/T and ⟨σ_yy⟩_y(s)/T against the distance from the clamp, both solvers (Part I;
Part II Fig. 2A's dashed planar curve), with the peak compression and its ladder error bar."""

from __future__ import annotations

from pathlib import Path

from repro.results import Store
from repro.studies import DEFAULT_SCENE as _D

from ._common import default_rows, finest_level_error, pyplot, save, scene_rows, solver_style

__all__ = ["main", "CAPTION", "CLAIMS"]

CAPTION = (
    f"Planar state, L̃ = {_D.L:g}, ν = {_D.nu:g}, T̃ = {_D.T:g}: transverse stress on the midline "
    "σ_yy(s, 0)/T (solid) and width-averaged ⟨σ_yy⟩_y/T (dashed) against the distance s from the clamp, "
    "for both solvers (finest converged level); the points mark the peak compression with its "
    "discretization error (ladder)."
)
CLAIMS = ("plane_compression_peak", "plane_linear_in_load")


def main(results: Store, out: Path) -> Path | None:
    """Draw the figure into ``out``; None when no planar row of the default scene is stored."""
    rows = default_rows(results, "planar")
    if rows.empty:
        return None
    allrows = scene_rows(results.observations(), _D.replace(state="planar"))
    plt = pyplot()
    fig, (ax, ax2) = plt.subplots(1, 2, figsize=(11, 3.8))
    for _, r in rows.iterrows():
        p = results.profiles(r.key)
        if not p:
            continue
        st = solver_style(r.solver)
        lab = f"{r.solver} ({int(r.n_triangles)} triangles)"
        for a in (ax, ax2):
            a.plot(p["s"], p["sigma_yy_mid"], "-", color=st["color"], label=f"{lab}, midline")
            a.plot(p["s"], p["sigma_yy_avg"], "--", color=st["color"], label=f"{lab}, width average")
        g = allrows[allrows.solver == r.solver]
        for tag in ("mid", "avg"):
            u = finest_level_error(g, f"peak_compression_{tag}")
            ax2.errorbar(
                [r[f"x_max_{tag}"]],
                [-r[f"peak_compression_{tag}"]],
                yerr=[u if u == u else 0.0],
                marker=st["marker"],
                color=st["color"],
                capsize=3,
                ls="none",
            )
    for a in (ax, ax2):
        a.axhline(0, color="k", lw=0.5)
        a.set_xlabel("distance from the clamp s / W")
        a.set_ylabel("σ_yy / T")
    ax2.set_ylim(-0.012, 0.004)
    ax2.set_title("zoom on the compressed zone")
    ax.legend(fontsize=7)
    return save(fig, out, "planar_profiles.png")
