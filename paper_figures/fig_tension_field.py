"""Tension-field state: zones map, and Φ²_TFT(x), Δ̃_TFT(x) − νT̃ against the planar ones (Fig. 6A–B)."""

from __future__ import annotations

from pathlib import Path

from repro.results import Store
from repro.studies import DEFAULT_SCENE as _D

from ._common import default_rows, pyplot, save, solver_style

__all__ = ["main", "CAPTION", "CLAIMS"]

CAPTION = (
    f"Tension field (ε = 0), L̃ = {_D.L:g}, ν = {_D.nu:g}, T̃ = {_D.T:g}: zones (yellow taut, green "
    "wrinkled, purple slack) per solver, and Φ²(x) from the slaving identity Δ̃ − νT̃ (and measured "
    "directly by the solver, points) against the planar Δ̃ − νT̃."
)
_SLAVING = r"$(\tilde\Delta - \nu\tilde T)/\tilde T$"
CLAIMS = (
    "tft_compression_free",
    "tft_slaving",
    "tft_sqrt_foot",
    "tft_taut_zone_shorter",
    "cm_inextensibility",
)


def main(results: Store, out: Path) -> Path | None:
    """Draw the figure into ``out``; None when no tension-field row of the default scene is stored."""
    tft = default_rows(results, "tension_field")
    if tft.empty:
        return None
    plane = default_rows(results, "planar")
    plt = pyplot()
    n = len(tft)
    fig, axes = plt.subplots(n + 1, 1, figsize=(10, 2.2 * (n + 1) + 1))
    for ax, (_, r) in zip(axes[:-1], tft.iterrows()):
        p = results.profiles(r.key)
        if "zone_grid" in p:
            ax.imshow(
                p["zone_grid"],
                extent=tuple(p["zone_grid_extent"]),
                origin="lower",
                aspect="auto",
                cmap="viridis",
                vmin=0,
                vmax=2,
            )
        ax.set_title(f"{r.solver}: zones (yellow taut, green wrinkled, purple slack)")
        ax.set_ylabel("y / W")
    ax = axes[-1]
    for _, r in tft.iterrows():
        p = results.profiles(r.key)
        c = solver_style(r.solver)["color"]
        if p:
            ax.plot(p["s"], p["phi2_slaving"] / r["T"], color=c, label=f"{r.solver} TFT: " + _SLAVING)
            if "solver_phi2_direct" in p:
                ax.plot(
                    r.L / 2 - abs(p["solver_phi2_direct_x"]),
                    p["solver_phi2_direct"] / r["T"],
                    ".",
                    color=c,
                    label=f"{r.solver} TFT: " + r"$\Phi^2$ measured / $\tilde T$",
                )
    for _, r in plane.iterrows():
        p = results.profiles(r.key)
        if p:
            ax.plot(
                p["s"],
                p["phi2_slaving"] / r["T"],
                ":",
                color=solver_style(r.solver)["color"],
                label=f"{r.solver} planar: " + _SLAVING,
            )
    ax.set_xlabel("distance from the clamp s / W")
    ax.legend(fontsize=7)
    return save(fig, out, "tension_field.png")
