"""Tension-field state: zones map, and Φ²_TFT(x), Δ̃_TFT(x) − νT̃ against the planar ones (Fig. 6A–B)."""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import default_rows, pyplot, save  # noqa: E402

CAPTION = ("Tension field (ε = 0), L̃ = 8, ν = 0.4, T̃ = 0.01: zones (taut / wrinkled / slack) per solver, and "
           "Φ²(x) from the slaving identity Δ̃ − νT̃ (and measured directly from the folds, dmesh) against the "
           "planar Δ̃ − νT̃.")


def make(store, out: Path) -> Path | None:
    tft = default_rows(store, "tension_field")
    if tft.empty:
        return None
    plane = default_rows(store, "planar")
    plt = pyplot()
    n = len(tft)
    fig, axes = plt.subplots(n + 1, 1, figsize=(10, 2.2 * (n + 1) + 1))
    for ax, (_, r) in zip(axes[:-1], tft.iterrows()):
        p = store.profiles(r.key)
        if "zone_grid" in p:
            ax.imshow(p["zone_grid"], extent=tuple(p["zone_grid_extent"]), origin="lower", aspect="auto",
                      cmap="viridis", vmin=0, vmax=2)
        ax.set_title(f"{r.solver}: zones (yellow taut, green wrinkled, purple slack)")
    ax = axes[-1]
    for _, r in tft.iterrows():
        p = store.profiles(r.key)
        if p:
            ax.plot(p["s"], p["phi2_slaving"] / r["T"], label=f"{r.solver} TFT: (Δ̃ − νT̃)/T̃")
            if "solver_phi2_direct" in p:
                ax.plot(r.L / 2 - abs(p["solver_phi2_direct_x"]), p["solver_phi2_direct"] / r["T"], ".",
                        label=f"{r.solver} TFT: Φ² measured / T̃")
    for _, r in plane.iterrows():
        p = store.profiles(r.key)
        if p:
            ax.plot(p["s"], p["phi2_slaving"] / r["T"], ":", label=f"{r.solver} planar: (Δ̃ − νT̃)/T̃")
    ax.set_xlabel("distance from the clamp s / W")
    ax.legend(fontsize=7)
    path = save(fig, out, "tension_field.png")
    plt.close(fig)
    return path
