"""Wrinkled state, Fig. 7: ζ(0, y) for several ε, shifted (A) and normalized by its maximum (B), A/λ
against ε (C), and (A/λ)/Φ_TFT(0) against T̃ (D)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from repro.results import Store

from ._common import (
    EPS_C,
    errorbar,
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
    "Wrinkled state (Fig. 7): (A) the transverse profile ζ(0, y) at the centre for several ε/ε_c "
    "(shifted vertically, each scaled to unit amplitude); (B) the same normalized by max |ζ(0, ·)|, "
    "unshifted; (C) A/λ at the centre against ε/ε_c; (D) (A/λ)/Φ_TFT(0) against T̃ (the T̃ sweep, "
    "Φ_TFT(0) of the same solver).  Error bars: discretization error from the ladder."
)
CLAIMS = (
    "wrinkle_amplitude_ratio_eps_independent",
    "wrinkle_amplitude_ratio_vs_tft",
    "wrinkle_half_width",
    "cm_amplitude",
)


def main(results: Store, out: Path) -> Path | None:
    """Draw the figure into ``out``; None when no wrinkled row of the ε sweep is stored."""
    t = sweep_table(results, "wrinkle_eps_sweep", ("amplitude_ratio",))
    if t.empty:
        return None
    plt = pyplot()
    fig, axes = plt.subplots(2, 2, figsize=(12, 8))
    (a1, a2), (a3, a4) = axes
    cmap = plt.get_cmap("viridis")
    shift = 0
    for solver, g in t.groupby("solver"):
        g = g.sort_values("x")
        st = solver_style(solver)
        for i, (_, r) in enumerate(g.iterrows()):
            p = results.profiles(r.key)
            if "zeta_center" not in p:
                continue
            z, y = p["zeta_center"], p["zeta_center_y"]
            top = float(np.abs(z).max()) or 1.0
            c = cmap(i / max(1, len(g) - 1))
            lab = f"{solver}, ε/ε_c = {r.x / EPS_C:.3g}"
            a1.plot(y, z / top + 2.5 * shift, ls=st["ls"], color=c, label=lab)
            a2.plot(y, z / top, ls=st["ls"], color=c, label=lab)
            shift += 1
        errorbar(a3, g.x.to_numpy() / EPS_C, g.amplitude_ratio, g.amplitude_ratio_u, solver, f"{solver}: A/λ")
    tt = sweep_table(results, "wrinkle_T_sweep", ("amplitude_ratio",))
    for solver, g in tt.groupby("solver") if not tt.empty else ():
        g = g.sort_values("x")
        xs, ys, us = [], [], []
        for _, r in g.iterrows():
            ref = reference_values(results, r.scene, "tension_field", "phi_center").get(solver)
            if ref and ref[0] > 0:
                xs.append(r.x)
                ys.append(r.amplitude_ratio / ref[0])
                rel = np.hypot(
                    np.nan_to_num(r.amplitude_ratio_u / r.amplitude_ratio), np.nan_to_num(ref[1] / ref[0])
                )
                us.append(abs(ys[-1]) * rel)
        if xs:
            errorbar(a4, np.array(xs), np.array(ys), np.array(us), solver, f"{solver}: (A/λ)/Φ_TFT(0)")
    a1.set_ylabel("ζ(0, y) / max|ζ|, shifted")
    a2.set_ylabel("ζ(0, y) / max|ζ|")
    for a in (a1, a2):
        a.set_xlabel("y / W")
    a1.legend(fontsize=6)
    logscale(a3, "x")
    a3.set_xlabel("ε / ε_c")
    a3.set_ylabel("A / λ")
    logscale(a4, "x")
    a4.set_xlabel("T̃")
    a4.set_ylabel("(A/λ) / Φ_TFT(0)")
    for a, missing in ((a3, "A/λ of the ε sweep"), (a4, "the wrinkled T̃ sweep and its tension-field rows")):
        legend_or_note(a, missing)
    return save(fig, out, "wrinkled_profiles.png")
