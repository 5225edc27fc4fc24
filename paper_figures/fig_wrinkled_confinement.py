"""Wrinkled state, Fig. 6: Φ²(x) measured from ζ (Eq. 9) and Δ̃(x) − νT̃ for several ε against their TFT
limits (A, B), Φ²(0) against ε with Φ²_TFT(0) (C), and |Φ²(0) − Φ²_TFT(0)| with ε^(1/2) (D)."""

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

__all__ = ["main", "CAPTION", "CLAIMS", "phi2_from_grid"]

CAPTION = (
    "Wrinkled state (Fig. 6): (A) the confinement Φ²(s) = ½∫(∂_yζ)² dy measured from the stored ζ grid "
    "(coarse: the figure's sampling grid, not the mesh) for several ε/ε_c, and the TFT Φ² (red; "
    "Δ̃_TFT − νT̃); (B) Δ̃(s) − νT̃ for the same ε and the TFT (red); (C) Φ²(0) from ζ against ε/ε_c, "
    "with Φ²_TFT(0) (dotted); (D) |Φ²(0) − Φ²_TFT(0)| with the paper's ε^(1/2).  Error bars: "
    "discretization error from the ladder."
)
CLAIMS = ("wrinkle_confinement_convergence", "wrinkle_contraction_convergence")


def phi2_from_grid(grid: np.ndarray, extent: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(s, Φ²(s)) from ζ on a regular (x, y) grid (shape n_x × n_y over ``extent`` = x₀, x₁, y₀, y₁):
    Eq. 9 with W = 1, on the half of the sheet next to the clamp at x₁ (s = x₁ − x)."""
    x0, x1, y0, y1 = (float(v) for v in extent)
    xs, ys = np.linspace(x0, x1, grid.shape[0]), np.linspace(y0, y1, grid.shape[1])
    dz = np.gradient(grid.astype(float), ys, axis=1)
    phi2 = 0.5 * np.trapezoid(dz * dz, ys, axis=1)
    half = xs >= 0
    return x1 - xs[half], phi2[half]


def main(results: Store, out: Path) -> Path | None:
    """Draw the figure into ``out``; None when no wrinkled row of the ε sweep is stored."""
    t = sweep_table(results, "wrinkle_eps_sweep", ("phi2_center",))
    if t.empty:
        return None
    plt = pyplot()
    fig, axes = plt.subplots(2, 2, figsize=(12, 8))
    (a1, a2), (a3, a4) = axes
    cmap = plt.get_cmap("viridis")
    allres: list[np.ndarray] = []
    for solver, g in t.groupby("solver"):
        g = g.sort_values("x")
        st = solver_style(solver)
        for i, (_, r) in enumerate(g.iterrows()):
            p = results.profiles(r.key)
            c = cmap(i / max(1, len(g) - 1))
            lab = f"{solver}, ε/ε_c = {r.x / EPS_C:.3g}"
            if "zeta_grid" in p:
                s, phi2 = phi2_from_grid(p["zeta_grid"], p["zeta_grid_extent"])
                a1.plot(s, phi2, ls=st["ls"], color=c, label=lab)
            if "phi2_slaving" in p:
                a2.plot(p["s"], p["phi2_slaving"], ls=st["ls"], color=c, label=lab)
        sc0 = g.iloc[0].scene
        for s2, (_, _, key) in reference_values(results, sc0, "tension_field", "delta_center").items():
            p = results.profiles(key)
            if s2 == solver and "phi2_slaving" in p:
                for a in (a1, a2):
                    a.plot(p["s"], p["phi2_slaving"], color="r", ls=st["ls"], lw=2, label=f"{solver}: TFT")
        x = g.x.to_numpy() / EPS_C
        errorbar(a3, x, g.phi2_center, g.phi2_center_u, solver, f"{solver}: Φ²(0; ε)")
        tft = reference_values(results, sc0, "tension_field", "phi2_center").get(solver)
        if tft:
            a3.axhline(tft[0], ls=":", color=st["color"], lw=1.5, label=f"{solver}: Φ²_TFT(0)")
            res = np.abs(g.phi2_center.to_numpy() - tft[0])
            u = np.sqrt(np.nan_to_num(g.phi2_center_u.to_numpy()) ** 2 + np.nan_to_num(tft[1]) ** 2)
            errorbar(a4, x, res, u, solver, f"{solver}: |Φ²(0) − Φ²_TFT(0)|")
            allres.append(np.vstack([x, res]))
    if allres:
        xr = np.hstack(allres)
        guide(a4, xr[0], xr[1], 0.5, "paper: ∝ ε^(1/2)")
        logscale(a4, "y")
    for a, lab in ((a1, "Φ²(s) from ζ"), (a2, r"$\tilde\Delta(s) - \nu\tilde T$")):
        a.set_xlabel("distance from the clamp s / W")
        a.set_ylabel(lab)
        legend_or_note(a, "profiles of the ε sweep", fontsize=6)
    for a, missing in ((a3, "Φ²(0) of the ε sweep"), (a4, "Φ²_TFT(0) (tension-field rows)")):
        logscale(a, "x")
        a.set_xlabel("ε / ε_c")
        legend_or_note(a, missing)
    a3.set_ylabel("Φ²(0)")
    a4.set_ylabel("|Φ²(0) − Φ²_TFT(0)|")
    return save(fig, out, "wrinkled_confinement.png")
