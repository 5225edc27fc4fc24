"""The branch study of the wrinkled state (``repro.branches``, ``studies.branch_summary``) on synthetic rows
with known answers: which starts are planned, what counts as a distinct minimum, when the default path
is not the lowest, and the λ spread among near-degenerate minima."""

from __future__ import annotations

import math

import pandas as pd
import pytest

from repro.branches import BRANCH_LEVEL, branch_starts, default_jobs, start_jobs, study_scenes
from repro.studies import branch_rows, branch_summary
from solvers import get_solver


def test_starts_are_the_threshold_mode_three_sinusoids_and_noise():
    assert branch_starts(7) == ("threshold", "sine6", "sine7", "sine8", "random")
    assert branch_starts(1) == ("threshold", "sine1", "sine2", "random")  # no sine0


class _Rows:
    """A store stand-in: ``get(key)`` returns the row stored for a job key."""

    def __init__(self, rows: dict[str, dict]) -> None:
        self.rows = rows

    def get(self, key: str) -> dict | None:
        return self.rows.get(key)


def test_sinusoid_starts_follow_the_default_wavelength():
    defaults = [j for j in default_jobs("ci", ["fem"])]
    assert len(defaults) == len(study_scenes("ci")) and all(j.scene.start == "default" for j in defaults)
    assert {j.resolution.level for j in defaults} == {BRANCH_LEVEL + get_solver("fem").ladder_shift.get(
        "wrinkled", 0)}
    version = {"fem": "v"}
    store = _Rows({defaults[0].key("v"): {"wrinkle_wavelength": 1 / 14},   # 7 periods across the width
                   defaults[1].key("v"): {"wrinkle_wavelength": math.nan}})  # no wrinkles found
    jobs = start_jobs(store, defaults[:3], version)
    by_scene = {}
    for j in jobs:
        by_scene.setdefault(j.scene.eps, []).append(j.scene.start)
    assert by_scene[defaults[0].scene.eps] == ["threshold", "sine6", "sine7", "sine8", "random"]
    assert by_scene[defaults[1].scene.eps] == ["threshold", "random"]
    assert by_scene[defaults[2].scene.eps] == ["threshold", "random"]  # no stored row at all


def _obs(rows: list[tuple[str, int, float, float, int]], eps: float) -> pd.DataFrame:
    """Observation rows (start, level, U, λ, zero crossings) of the default wrinkled scene at ``eps``."""
    sc = [s for s in study_scenes("ci") if math.isclose(s.eps, eps)][0]
    return pd.DataFrame([{"solver": "fem", "state": "wrinkled", "L": sc.L, "nu": sc.nu, "T": sc.T,
                          "eps": sc.eps, "start": st, "level": lv, "status": "ok", "U": U,
                          "wrinkle_wavelength": lam, "wrinkle_count": n, "cert_certified": 1.0,
                          "cert_n_negative": 0.0, "rows_per_wavelength": 12.0}
                         for st, lv, U, lam, n in rows])


def test_summary_finds_a_lower_branch_and_the_spread_within_the_discretization_error():
    eps = study_scenes("ci")[0].eps
    lv = BRANCH_LEVEL
    obs = _obs([("default", lv, -1.0000, 0.080, 11),
                ("threshold", lv, -1.0000, 0.080, 11),   # the same minimum again
                ("sine5", lv, -1.0003, 0.100, 9),       # lower, and 3e-4 below: within u_disc = 5e-4
                ("sine7", lv, -0.9990, 0.071, 13),      # higher, 1e-3 above the lowest: outside
                ("default", lv + 1, -1.0005, 0.081, 11)], eps)  # the ladder's next level: u_disc(U)
    s = branch_summary(obs, "ci", ["fem"]).iloc[0]
    assert s["starts"] == 4 and s["distinct minima"] == 3
    assert s["default path is lowest"] == "NO" and s["lowest from"] == "sine5"
    assert s["λ lowest"] == 0.100 and s["λ default path"] == 0.080
    assert s["U default − U lowest"] == pytest.approx(3e-4)
    assert s["u_disc(U)"] == pytest.approx(5e-4)
    assert s["λ spread within u_disc"] == pytest.approx(0.020)  # 0.100 − 0.080; 0.071 is too high
    rows = branch_rows(obs, "ci", ["fem"])
    assert list(rows.start) == ["sine5", "default", "threshold", "sine7"]  # lowest energy first, one level


def test_summary_of_a_unique_minimum():
    """Starts that reach one minimum (λ equal to rounding) have no spread, whatever u_disc."""
    eps = study_scenes("ci")[1].eps
    rows = [("default", BRANCH_LEVEL, -2.0, 0.09, 10), ("random", BRANCH_LEVEL, -2.0 - 1e-19, 0.0900001, 10)]
    s = branch_summary(_obs(rows, eps), "ci", ["fem"]).iloc[0]
    assert s["distinct minima"] == 1 and s["default path is lowest"] == "yes"
    assert math.isnan(s["u_disc(U)"]) and s["λ spread within u_disc"] == 0.0  # no finer level stored
    s = branch_summary(_obs(rows + [("default", BRANCH_LEVEL + 1, -2.1, 0.091, 10)], eps), "ci",
                       ["fem"]).iloc[0]
    assert s["u_disc(U)"] == pytest.approx(0.1) and s["λ spread within u_disc"] == 0.0


def test_cli_refuses_a_selection(capsys):
    from repro.cli import main

    assert main(["branches", "-k", "fem"]) == 2
    assert "restrict it with --solver" in capsys.readouterr().err
