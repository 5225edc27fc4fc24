"""Planar σ_yy(x, 0)/T and ⟨σ_yy⟩_y(x)/T against the distance from the clamp, both solvers (Part I;
Part II Fig. 2A's dashed planar curve).  Made from stored results; never re-solves."""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import default_rows, pyplot, save  # noqa: E402

CAPTION = ("Planar state, L̃ = 8, ν = 0.4, T̃ = 0.01: transverse stress on the midline σ_yy(s, 0)/T (solid) and "
           "width-averaged ⟨σ_yy⟩_y/T (dashed) against the distance s from the clamp, for both solvers.")


def make(store, out: Path) -> Path | None:
    rows = default_rows(store, "planar")
    if rows.empty:
        return None
    plt = pyplot()
    fig, (ax, ax2) = plt.subplots(1, 2, figsize=(11, 3.8))
    for _, r in rows.iterrows():
        p = store.profiles(r.key)
        if not p:
            continue
        lab = f"{r.solver} ({int(r.n_triangles)} triangles)"
        for a in (ax, ax2):
            a.plot(p["s"], p["sigma_yy_mid"], "-", label=f"{lab}, midline")
            a.plot(p["s"], p["sigma_yy_avg"], "--", label=f"{lab}, width average")
    for a in (ax, ax2):
        a.axhline(0, color="k", lw=0.5)
        a.set_xlabel("distance from the clamp s / W")
        a.set_ylabel("σ_yy / T")
    ax2.set_ylim(-0.012, 0.004)
    ax2.set_title("zoom on the compressed zone")
    ax.legend(fontsize=7)
    path = save(fig, out, "planar_profiles.png")
    plt.close(fig)
    return path
