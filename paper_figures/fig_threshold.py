"""Part I's threshold: ε_c(L̃) from both solvers, and the buckling mode at L̃ = 8 (Part II Fig. 9)."""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import default_rows, pyplot, save  # noqa: E402

CAPTION = ("Buckling threshold: ε_c against L̃ (ν = 0.4; finest stored level; dashed: the paper's ε_c ≈ 1e-6), "
           "and the first mode at L̃ = 8 along the midline and across the width at its peak.")


def make(store, out: Path) -> Path | None:
    obs = store.observations()
    if obs.empty or "eps_c" not in obs:
        return None
    ok = obs[(obs.state == "buckling") & (obs.nu == 0.4) & (obs.status == "ok")]
    b = ok[ok["T"] == 0.01]
    if b.empty:
        return None
    plt = pyplot()
    fig, (a1, a2, a3) = plt.subplots(1, 3, figsize=(15, 4))
    for T, style, tag in ((0.01, "o-", "T̃ = 0.01"), (1e-6, "s--", "T̃ = 1e-6 (small-strain limit)")):
        for solver, g in ok[ok["T"] == T].groupby("solver"):
            g = g[g.level == g.level.max()].sort_values("L")
            if g.L.nunique() > 2:
                a1.plot(g.L, g.eps_c, style, label=f"{solver}, {tag}")
    a1.axhline(1e-6, ls="--", color="gray")
    a1.set_xlabel("L̃")
    a1.set_ylabel("ε_c")
    a1.set_xscale("log")
    a1.legend(fontsize=7)
    for _, r in default_rows(store, "buckling").iterrows():
        p = store.profiles(r.key)
        if p:
            a2.plot(p["mode_x"], p["mode_centerline"], label=r.solver)
            a3.plot(p["mode_y"], p["mode_transverse"], label=r.solver)
    a2.set_xlabel("x / W")
    a2.set_ylabel("ζ₁ (row of its maximum)")
    a3.set_xlabel("y / W")
    a3.set_ylabel("ζ₁(x_peak, y)")
    a2.legend()
    path = save(fig, out, "threshold.png")
    plt.close(fig)
    return path
