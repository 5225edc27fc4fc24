"""Solver cost bounds count the solving thread's CPU time (solvers.api.budget_clock), not wall time:
a loaded machine (the thread descheduled, wall time passing) must give the same rows as an idle one."""

from __future__ import annotations

import time

import numpy as np

from solvers.api import budget_clock
from tests.solvers.double_well import double_well


def test_budget_clock_ignores_time_the_thread_does_not_run():
    c0, t0 = budget_clock(), time.perf_counter()
    time.sleep(0.3)  # what a descheduled thread sees on a loaded machine: wall time passes, no CPU
    assert time.perf_counter() - t0 >= 0.3
    assert budget_clock() - c0 < 0.1


def test_budget_clock_counts_work():
    c0 = budget_clock()
    x = 0.0
    while budget_clock() - c0 < 0.05:
        x += float(np.sum(np.arange(1000.0)))
    assert budget_clock() - c0 >= 0.05 and x > 0


def _minimize(time_limit: float):
    from solvers.dmesh.nc_newton import nc_newton_minimize

    U, g, H = double_well()
    return nc_newton_minimize(U, g, H, np.zeros(2), np.ones(2), force_scale=1.0, nc_tol=1e-8, nc_length=0.1,
                              rtol=1e-10, time_limit=time_limit)


def test_dmesh_minimizer_is_not_cut_short_by_wall_time(monkeypatch):
    """Wall time jumping 100 s per reading (a heavily loaded machine) does not stop the minimizer."""
    import solvers.dmesh.nc_newton as mod

    clock = iter(np.arange(0.0, 1e6, 100.0))
    monkeypatch.setattr(mod.time, "perf_counter", lambda: float(next(clock)))
    res = _minimize(time_limit=10.0)
    assert res.converged, res.message


def test_dmesh_minimizer_stops_on_its_cpu_budget(monkeypatch):
    """The bound still binds: a CPU clock that advances 100 s per reading stops it at the first check."""
    import solvers.dmesh.nc_newton as mod

    clock = iter(np.arange(0.0, 1e6, 100.0))
    monkeypatch.setattr(mod, "budget_clock", lambda: float(next(clock)))
    res = _minimize(time_limit=10.0)
    assert not res.converged and "time limit" in res.message


def test_fem_tension_field_is_not_cut_short_by_wall_time(monkeypatch):
    """fem's tension-field budget (10 s at ci −2) holds though wall time jumps 1000 s per reading: the
    load of the machine does not turn a converging solve into NOT CONVERGED (it did, 2026-12-20)."""
    import time as _time

    from solvers.api import Resolution, Scene
    from solvers.fem.tension_field import solve_tension_field

    real = _time.perf_counter
    state = {"n": 0}

    def jumping() -> float:
        state["n"] += 1
        return real() + 1000.0 * state["n"]

    monkeypatch.setattr(_time, "perf_counter", jumping)
    sol = solve_tension_field(Scene(state="tension_field"), Resolution("ci", -2))
    assert sol.meta.converged, sol.meta.message


def test_fem_newton_stops_on_its_cpu_budget(monkeypatch):
    """The bound still binds: a CPU clock past the deadline stops fem's tension-field Newton."""
    import solvers.fem.semismooth as newton
    from solvers.api import Resolution, Scene
    from solvers.fem.tension_field import solve_tension_field

    clock = iter(np.arange(0.0, 1e9, 1000.0))
    monkeypatch.setattr(newton, "budget_clock", lambda: float(next(clock)))
    sol = solve_tension_field(Scene(state="tension_field"), Resolution("ci", -2), time_budget=10.0)
    assert not sol.meta.converged and "budget" in sol.meta.message
