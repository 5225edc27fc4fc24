"""Extreme scenes: a hang is killed at its limit, an exception becomes a clear error, never a pass."""

import time

import numpy as np

from repro import extremes as E
from solvers.api import Scene
from tests.repro.fakes import FakeSolver


class _Hang(FakeSolver):
    def solve(self, scene, resolution):
        time.sleep(60)


def test_hang_is_killed(monkeypatch):
    monkeypatch.setattr(E, "get_solver", lambda name: _Hang())
    ex = E.Extreme("hang", Scene(), 0, "must not hang")
    t0 = time.perf_counter()
    row = E.run_extreme(ex, "fem", timeout=1.0)
    assert row["outcome"] == "timeout" and time.perf_counter() - t0 < 10


def test_exception_is_a_clear_error(monkeypatch):
    monkeypatch.setattr(E, "get_solver", lambda name: FakeSolver(fail_T=0.01))
    row = E.run_extreme(E.Extreme("boom", Scene(), 0, "x"), "fem", timeout=30)
    assert row["outcome"] == "error" and "Singular matrix" in row["detail"]


def test_unconverged_and_violated_expectations(monkeypatch):
    monkeypatch.setattr(E, "get_solver", lambda name: FakeSolver(unconverged_T=0.01))
    assert E.run_extreme(E.Extreme("u", Scene(), 0, "x"), "fem", timeout=30)["outcome"] == "not converged"
    monkeypatch.setattr(E, "get_solver", lambda name: FakeSolver())
    bad = E.Extreme("w", Scene(), 0, "impossible", lambda o: o["peak_compression_mid"] > 1e9)
    assert E.run_extreme(bad, "fem", timeout=30)["outcome"] == "wrong"
    nan = E.Extreme("n", Scene(), 0, "nan is never ok", lambda o: np.isfinite(o["delta_center_over_nuT"] * np.nan))
    assert E.run_extreme(nan, "fem", timeout=30)["outcome"] == "wrong"


def test_missing_state_is_skipped(monkeypatch):
    monkeypatch.setattr(E, "get_solver", lambda name: FakeSolver())
    row = E.run_extreme(E.Extreme("s", Scene(state="buckling"), 0, "x"), "fem")
    assert row["outcome"] == "skipped"
