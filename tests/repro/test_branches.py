"""The branch study of the wrinkled state (``repro.branches``, ``studies.branch_summary``) on synthetic rows
with known answers: which starts are planned, what counts as a distinct minimum, when the default path
is not the lowest, and the λ spread among near-degenerate minima."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from repro import verdict as V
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


# -- the claims use the branch study (repro.evaluate._BranchTerms) -----------------------------------

def _wavelength_store(tmp_path, branch_rows: list[tuple[str, float, float]], eps_index: int = 0):
    """A store with λ = 0.3·(ε/1e-6)^(1/4) on every scene and level of ``wrinkle_wavelength_eps`` (fem),
    U = −1 − level·1e-4 (so u_disc(U) = 1e-4 at the study's level), and the extra starts
    ``branch_rows`` (start, ΔU against the default, λ) at the study's level of scene ``eps_index``."""
    from repro.claims import by_id
    from repro.execute import SCENE_COLUMNS
    from repro.plan import LADDER, Job, claim_scenes, resolution_for
    from repro.results import Store

    c = by_id("wrinkle_wavelength_eps")
    store = Store(tmp_path / "ci")

    def put(sc, res, U, lam):
        row = {k: getattr(sc, k) for k in SCENE_COLUMNS}
        row.update(key=Job("fem", sc, res).key("v"), solver="fem", level=res.level, status="ok",
                   converged=True, U=U, wrinkle_wavelength=lam, wrinkle_count=round(1 / lam),
                   iterations=1, residual=0.0, wall_time=1.0, message="")
        store.put(row)

    scenes = claim_scenes(c, "ci")
    for lv in LADDER:
        res = resolution_for("fem", c, "ci", lv)
        for sc in scenes:
            put(sc, res, -1.0 - res.level * 1e-4, 0.3 * (sc.eps / 1e-6) ** 0.25)
    sc = study_scenes("ci")[eps_index]
    res = resolution_for("fem", c, "ci", 0).__class__("ci", BRANCH_LEVEL)
    for start, dU, lam in branch_rows:
        put(sc.replace(start=start), res, -1.0 - BRANCH_LEVEL * 1e-4 + dU, lam)
    return c, store


def _evaluate(c, store):
    from repro.evaluate import evaluate

    return evaluate(c, "fem", store, "ci", version="v")


def test_claim_uncertainty_includes_the_spread_of_near_degenerate_minima(tmp_path):
    c, store = _wavelength_store(tmp_path, [])
    alone = _evaluate(c, store)
    assert alone.value == pytest.approx(0.25, abs=1e-12) and alone.u_fit == pytest.approx(0.0, abs=1e-12)
    # a second minimum 0.5 u_disc(U) below the default path with λ 20 % longer: not resolvable on this mesh
    lam0 = 0.3 * (study_scenes("ci")[0].eps / 1e-6) ** 0.25
    c, store = _wavelength_store(tmp_path / "b", [("sine3", -0.5e-4, 1.2 * lam0)])
    both = _evaluate(c, store)
    assert both.value == pytest.approx(0.25, abs=1e-12)  # the value is the default path's
    lx = np.log([sc.eps for sc in study_scenes("ci")])
    w0 = (lx[0] - lx.mean()) / ((lx - lx.mean()) ** 2).sum()
    assert both.u_fit == pytest.approx(abs(w0) * 0.2, rel=1e-9)  # ∂p/∂ln λ₀ · spread/λ₀
    assert "branch study" in both.evidence and "2 minima" in both.evidence


def test_a_default_path_above_the_lowest_minimum_cannot_pass_or_fail(tmp_path):
    lam0 = 0.3 * (study_scenes("ci")[1].eps / 1e-6) ** 0.25
    c, store = _wavelength_store(tmp_path, [("sine9", -5e-4, 0.7 * lam0)], eps_index=1)  # 5 u_disc lower
    res = _evaluate(c, store)
    assert res.verdict == V.INCONCLUSIVE and res.reason.startswith(f"indicative only, would be {V.PASS}")
    assert "not the lowest-energy minimum" in res.reason and "sine9" in res.reason
    # without the lower branch, the same claim is only outside the domain
    c, store = _wavelength_store(tmp_path / "b", [("sine9", +5e-4, 0.7 * lam0)], eps_index=1)
    assert "lowest-energy" not in _evaluate(c, store).reason


def test_power_law_propagates_point_errors():
    from repro.fit import FITS

    x = np.array([1.0, 2.0, 4.0, 8.0, 16.0])
    y = x**0.25
    p, u = FITS["power_law"](x, y, np.full(5, np.nan))
    assert p == pytest.approx(0.25) and u == pytest.approx(0.0, abs=1e-12)
    p, u = FITS["power_law"](x, y, np.array([0.0, 0.0, 0.0, 0.0, 0.01 * y[-1]]))
    lx = np.log(x)
    assert u == pytest.approx(0.01 * (lx[-1] - lx.mean()) / ((lx - lx.mean()) ** 2).sum())
