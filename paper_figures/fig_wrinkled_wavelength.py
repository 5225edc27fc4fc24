"""Wrinkled state, Fig. 8: λ(ε) with the ε^(1/4) line (A), λ ε^(−1/4) against T̃ (B), and λ against L̃
with CM's L̃^(1/2) and scenario B's L̃^(1/4) (C; the paper's open question, §V.C)."""

from __future__ import annotations

from pathlib import Path

from repro.results import Store

from ._common import EPS_C, errorbar, guide, legend_or_note, logscale, pyplot, save, sweep_table

__all__ = ["main", "CAPTION", "CLAIMS"]

CAPTION = (
    "Wrinkled state (Fig. 8): (A) the wavelength λ at the centre against ε/ε_c (log–log) with the "
    "paper's ε^(1/4); (B) λ (ε/ε_c)^(−1/4) against T̃ (the T̃ sweep); (C) λ against L̃ (the L̃ sweep) with "
    "CM's L̃^(1/2) (scenario A) and L̃^(1/4) (scenario B).  Error bars: discretization error from the "
    "ladder."
)
CLAIMS = ("wrinkle_wavelength_eps", "wrinkle_wavelength_tension_independent", "cm_wavelength_length")


def main(results: Store, out: Path) -> Path | None:
    """Draw the figure into ``out``; None when no wrinkled row of the ε sweep is stored."""
    t = sweep_table(results, "wrinkle_eps_sweep", ("wrinkle_wavelength",))
    if t.empty:
        return None
    plt = pyplot()
    fig, (a1, a2, a3) = plt.subplots(1, 3, figsize=(16, 4.2))
    for solver, g in t.groupby("solver"):
        g = g.sort_values("x")
        errorbar(
            a1, g.x.to_numpy() / EPS_C, g.wrinkle_wavelength, g.wrinkle_wavelength_u, solver, f"{solver}: λ"
        )
    guide(a1, t.x.to_numpy() / EPS_C, t.wrinkle_wavelength.to_numpy(), 0.25, "paper: ∝ ε^(1/4)")
    tt = sweep_table(results, "wrinkle_T_sweep", ("wrinkle_wavelength",))
    for solver, g in tt.groupby("solver") if not tt.empty else ():
        g = g.sort_values("x")
        f = (g.eps.to_numpy() / EPS_C) ** -0.25
        errorbar(
            a2, g.x, g.wrinkle_wavelength * f, g.wrinkle_wavelength_u * f, solver, f"{solver}: λ ε^(−1/4)"
        )
    tl = sweep_table(results, "wrinkle_L_sweep", ("wrinkle_wavelength",))
    for solver, g in tl.groupby("solver") if not tl.empty else ():
        g = g.sort_values("x")
        errorbar(a3, g.x, g.wrinkle_wavelength, g.wrinkle_wavelength_u, solver, f"{solver}: λ")
    if not tl.empty:
        guide(
            a3, tl.x.to_numpy(), tl.wrinkle_wavelength.to_numpy(), 0.5, "CM (scenario A): ∝ L̃^(1/2)", ls="--"
        )
        guide(a3, tl.x.to_numpy(), tl.wrinkle_wavelength.to_numpy(), 0.25, "scenario B: ∝ L̃^(1/4)")
    for a in (a1, a3):
        logscale(a, "y")
        a.set_ylabel("λ / W")
    for a, xl, missing in ((a1, "ε / ε_c", "the ε sweep"), (a2, "T̃", "the wrinkled T̃ sweep"),
                           (a3, "L̃", "the wrinkled L̃ sweep")):
        logscale(a, "x")
        a.set_xlabel(xl)
        legend_or_note(a, missing)
    a2.set_ylabel("λ (ε/ε_c)^(−1/4) / W")
    return save(fig, out, "wrinkled_wavelength.png")
