"""Work–precision: relative error against wall time, one panel per state, every solver × observable."""

from __future__ import annotations

from pathlib import Path

from repro.results import Store

from ._common import pyplot, save, solver_style

__all__ = ["main", "CAPTION", "CLAIMS"]

CAPTION = (
    "Error against run time: relative error (against the Richardson extrapolation of the three finest "
    "levels) of each headline observable, per solver and state, over the refinement ladder; where a "
    "coarser level does not resolve the wrinkles, against the finest level (no order), and where the "
    "finest does not, no error is drawn (the panel names the series)."
)
CLAIMS: tuple[str, ...] = ()


def _kind(g) -> str:
    """The series' ``reference_kind`` (``repro.workprecision.REFERENCE_KINDS``; "richardson" for rows of
    older code, which have none)."""
    if "reference_kind" not in g:
        return "richardson"
    kinds = set(g.reference_kind.dropna())
    return "none" if kinds == {"none"} else "finest" if "finest" in kinds else "richardson"


def main(results: Store, out: Path) -> Path | None:
    """Draw the figure into ``out``; None when ``work_precision.csv`` is not stored."""
    df = results.table("work_precision")
    if df.empty:
        return None
    plt = pyplot()
    states = list(dict.fromkeys(df.state))
    fig, axes = plt.subplots(1, len(states), figsize=(5 * len(states), 4), squeeze=False)
    for ax, st in zip(axes[0], states):
        missing = []
        for (solver, obs), g in df[df.state == st].groupby(["solver", "observable"]):
            kind = _kind(g)
            if kind == "none":  # the finest level does not resolve λ: no reference, no error (workprecision)
                missing.append(f"{solver}: {obs}")
                continue
            # NOTE: where the ladder's order could not be measured the reference is the finest value itself,
            # whose error is then 0 by construction: such points are not measurements and are not drawn
            g = g[g.rel_error > 0].sort_values("wall_time")
            style = solver_style(solver)
            note = " (vs finest level)" if kind == "finest" else ""
            ax.loglog(g.wall_time, g.rel_error, marker=style["marker"], ls=style["ls"],
                      label=f"{solver}: {obs}{note}")
        if missing:
            ax.text(0.02, 0.02, "no error measurable (finest level under-resolved):\n" + "\n".join(missing),
                    transform=ax.transAxes, fontsize=6, va="bottom")
        ax.axhline(1e-2, color="gray", lw=0.5)
        ax.axhline(1e-3, color="gray", lw=0.5)
        ax.set_title(st)
        ax.set_xlabel("wall time [s]")
        ax.set_ylabel("relative error")
        ax.legend(fontsize=7)
    return save(fig, out, "work_precision.png")
