"""Shared helpers of the figure scripts: find stored observations, open a matplotlib figure."""

from __future__ import annotations

from pathlib import Path

import pandas as pd


def default_rows(store, state: str, L: float = 8.0, nu: float = 0.4, T: float = 0.01) -> pd.DataFrame:
    """Finest stored, successful observation of the default scene per solver."""
    obs = store.observations()
    if obs.empty:
        return obs
    sel = obs[(obs.state == state) & (obs.L == L) & (obs.nu == nu) & (obs["T"] == T) & (obs.status == "ok")]
    return sel.sort_values("level").groupby("solver").tail(1)


def pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def save(fig, out: Path, name: str) -> Path:
    out.mkdir(parents=True, exist_ok=True)
    path = out / name
    fig.savefig(path, dpi=120, bbox_inches="tight")
    return path
