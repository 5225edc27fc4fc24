"""Wrinkled state, Fig. 3: σ_yy(x, 0) for several ε against the planar one (A), the maximal compression
against ε with the ε^(1/4) line (B), and the compressed zone's extent d against ε with the planar d (C)."""

from __future__ import annotations

from pathlib import Path

from repro.results import Store

from ._common import (
    EPS_C,
    errorbar,
    guide,
    logscale,
    pyplot,
    reference_values,
    save,
    solver_style,
    sweep_table,
)

__all__ = ["main", "CAPTION", "CLAIMS"]

CAPTION = (
    "Wrinkled state (Fig. 3), ε sweep of the tier: (A) σ_yy(s, 0)/T on the midline for several ε/ε_c "
    "(finest converged level; dashed: planar, dotted: tension field); (B) the maximal compression, width "
    "average (filled) and midline (open), against ε/ε_c with the paper's ε^(1/4) line; (C) the extent of "
    "the compressed zone d = |x_max − x*| (midline) with the planar d (dashed).  Error bars: "
    "discretization error from the ladder."
)
CLAIMS = (
    "wrinkle_compression_collapse",
    "wrinkle_compression_below_plane",
    "wrinkle_compressed_extent",
    "wrinkle_stress_to_tft",
)


def main(results: Store, out: Path) -> Path | None:
    """Draw the figure into ``out``; None when no wrinkled row of the ε sweep is stored."""
    t = sweep_table(results, "wrinkle_eps_sweep", ("peak_compression_avg", "peak_compression_mid", "d_mid"))
    if t.empty:
        return None
    plt = pyplot()
    fig, (a1, a2, a3) = plt.subplots(1, 3, figsize=(16, 4.2))
    cmap = plt.get_cmap("viridis")
    for solver, g in t.groupby("solver"):
        g = g.sort_values("x")
        st = solver_style(solver)
        for i, (_, r) in enumerate(g.iterrows()):
            p = results.profiles(r.key)
            if "sigma_yy_mid" in p:
                a1.plot(
                    p["s"],
                    p["sigma_yy_mid"],
                    ls=st["ls"],
                    color=cmap(i / max(1, len(g) - 1)),
                    label=f"{solver}, ε/ε_c = {r.x / EPS_C:.3g}",
                )
        x = g.x.to_numpy() / EPS_C
        errorbar(a2, x, g.peak_compression_avg, g.peak_compression_avg_u, solver, f"{solver}: width average")
        errorbar(
            a2, x, g.peak_compression_mid, g.peak_compression_mid_u, solver, f"{solver}: midline", mfc="none"
        )
        errorbar(a3, x, g.d_mid, g.d_mid_u, solver, f"{solver}: d (midline)")
        sc0 = g.iloc[0].scene
        for state, ls in (("planar", "--"), ("tension_field", ":")):
            for s2, (v, _, key) in reference_values(results, sc0, state, "d_mid").items():
                if s2 != solver:
                    continue
                if state == "planar":
                    a3.axhline(v, ls="--", color=st["color"], lw=1, label=f"{solver}: planar d")
                p = results.profiles(key)
                if "sigma_yy_mid" in p:
                    a1.plot(
                        p["s"],
                        p["sigma_yy_mid"],
                        ls=ls,
                        color="k" if state == "planar" else "r",
                        lw=1,
                        label=f"{solver}, {state.replace('_', ' ')}",
                    )
    x = t.x.to_numpy() / EPS_C
    guide(a2, x, t.peak_compression_avg.to_numpy(), 0.25, "paper: ∝ ε^(1/4)")
    guide(a3, x, t.d_mid.to_numpy(), 1 / 9, "paper: ∝ ε^(1/9)")
    a1.axhline(0, color="k", lw=0.5)
    a1.set_xlabel("distance from the clamp s / W")
    a1.set_ylabel("σ_yy(s, 0) / T")
    a1.legend(fontsize=6)
    for a in (a2, a3):
        logscale(a, "x")
        logscale(a, "y")
        a.set_xlabel("ε / ε_c")
        a.legend(fontsize=7)
    a2.set_ylabel("max compression / T")
    a3.set_ylabel("d / W")
    return save(fig, out, "wrinkled_stress.png")
