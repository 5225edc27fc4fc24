"""The report's tension-field cross-check: error bars from the ladder, convergence flag, agreement."""

from __future__ import annotations

import pandas as pd

from repro.report import CONVERGED_REL, tft_cross_check


def _obs(solver: str, x_star: list[float], U: list[float], converged: bool = True) -> list[dict]:
    return [{"solver": solver, "state": "tension_field", "L": 8.0, "nu": 0.4, "T": 0.01, "status": "ok",
             "converged": converged, "level": lv, "x_star_mid": xs, "U": u, "energy_gain_fraction": -1.0 - u,
             "U_over_T2": u / 1e-4, "delta_center": 0.02}
            for lv, xs, u in zip((-2, -1, 0), x_star, U)]


def test_cross_check_agreement_and_convergence() -> None:
    # fem: x* converges at order 2 (differences 4e-3, 1e-3); dmesh: drifting (differences 0.1, 0.05)
    rows = _obs("fem", [0.455, 0.451, 0.450], [-1.001, -1.0011, -1.00111]) + \
        _obs("dmesh", [0.65, 0.55, 0.50], [-1.0005, -1.0008, -1.0009])
    t = tft_cross_check(pd.DataFrame(rows)).set_index("observable")
    xs = t.loc["x*_TFT (x_star_mid)"]
    # fem: GCI = 1.25·1e-3/(2²−1) ≈ 4.2e-4 → relative 9e-4 ≤ 1e-3: converged
    assert xs["fem"].startswith("0.45 ± 0.00042 (converged")
    assert "not converged" in xs["dmesh"]
    # |0.50 − 0.45| = 0.05 against 2·√(GCI_dmesh² + GCI_fem²) with GCI_dmesh = 1.25·0.05/(2 − 1) = 0.0625
    assert xs["agreement"].startswith("agree")
    # a sharply different value with small error bars disagrees
    rows2 = _obs("fem", [0.455, 0.451, 0.450], [-1.0] * 3) + _obs("dmesh", [0.80, 0.80, 0.80], [-1.0] * 3)
    t2 = tft_cross_check(pd.DataFrame(rows2)).set_index("observable")
    assert t2.loc["x*_TFT (x_star_mid)", "agreement"].startswith("DISAGREE")
    assert CONVERGED_REL == 1e-3


def test_cross_check_ignores_unconverged_solves() -> None:
    rows = (_obs("fem", [0.455, 0.451, 0.450], [-1.0] * 3)
            + _obs("dmesh", [0.5] * 3, [-1.0] * 3, converged=False))
    t = tft_cross_check(pd.DataFrame(rows))
    assert "dmesh" not in t.columns and "agreement" not in t.columns
