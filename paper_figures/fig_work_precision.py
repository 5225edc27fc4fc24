"""Work–precision: relative error against wall time, one panel per state, every solver × observable."""

from __future__ import annotations

from pathlib import Path

from repro.results import Store

from ._common import pyplot, save, solver_style

__all__ = ["main", "CAPTION", "CLAIMS"]

CAPTION = (
    "Error against run time: relative error (against the Richardson extrapolation of the three finest "
    "levels) of each headline observable, per solver and state, over the refinement ladder."
)
CLAIMS: tuple[str, ...] = ()


def main(results: Store, out: Path) -> Path | None:
    """Draw the figure into ``out``; None when ``work_precision.csv`` is not stored."""
    df = results.table("work_precision")
    if df.empty:
        return None
    plt = pyplot()
    states = list(dict.fromkeys(df.state))
    fig, axes = plt.subplots(1, len(states), figsize=(5 * len(states), 4), squeeze=False)
    for ax, st in zip(axes[0], states):
        for (solver, obs), g in df[df.state == st].groupby(["solver", "observable"]):
            # NOTE: where the ladder's order could not be measured the reference is the finest value itself,
            # whose error is then 0 by construction: such points are not measurements and are not drawn
            g = g[g.rel_error > 0].sort_values("wall_time")
            style = solver_style(solver)
            ax.loglog(
                g.wall_time, g.rel_error, marker=style["marker"], ls=style["ls"], label=f"{solver}: {obs}"
            )
        ax.axhline(1e-2, color="gray", lw=0.5)
        ax.axhline(1e-3, color="gray", lw=0.5)
        ax.set_title(st)
        ax.set_xlabel("wall time [s]")
        ax.set_ylabel("relative error")
        ax.legend(fontsize=7)
    return save(fig, out, "work_precision.png")
