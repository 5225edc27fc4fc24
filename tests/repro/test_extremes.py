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
    row = E.run_extreme(ex, "fem", timeout=1.0, start_method="fork")
    assert row["outcome"] == "timeout" and time.perf_counter() - t0 < 10


def test_exception_is_a_clear_error(monkeypatch):
    monkeypatch.setattr(E, "get_solver", lambda name: FakeSolver(fail_T=0.01))
    row = E.run_extreme(E.Extreme("boom", Scene(), 0, "x"), "fem", timeout=30, start_method="fork")
    assert row["outcome"] == "error" and "Singular matrix" in row["detail"]


def test_unconverged_and_violated_expectations(monkeypatch):
    monkeypatch.setattr(E, "get_solver", lambda name: FakeSolver(unconverged_T=0.01))
    out = E.run_extreme(E.Extreme("u", Scene(), 0, "x"), "fem", timeout=30, start_method="fork")
    assert out["outcome"] == "not converged"
    monkeypatch.setattr(E, "get_solver", lambda name: FakeSolver())
    bad = E.Extreme("w", Scene(), 0, "impossible", lambda o: o["peak_compression_mid"] > 1e9)
    assert E.run_extreme(bad, "fem", timeout=30, start_method="fork")["outcome"] == "wrong"
    nan = E.Extreme("n", Scene(), 0, "nan is never ok",
                    lambda o: np.isfinite(o["delta_center_over_nuT"] * np.nan))
    assert E.run_extreme(nan, "fem", timeout=30, start_method="fork")["outcome"] == "wrong"


def test_missing_state_is_skipped(monkeypatch):
    monkeypatch.setattr(E, "get_solver", lambda name: FakeSolver())
    row = E.run_extreme(E.Extreme("s", Scene(state="buckling"), 0, "x"), "fem", start_method="fork")
    assert row["outcome"] == "skipped"


def test_buckling_observables_of_an_empty_spectrum() -> None:
    """A buckling solve that found no mode (and says so) gives NaN observables, not an exception."""
    import math

    import numpy as np

    from repro.observables import buckling_observables
    from solvers.api import Spectrum

    class _Sol:
        scene = Scene(state="buckling")
        spectrum = Spectrum(values=np.zeros(0), sample_mode=lambda k, x, y: np.zeros_like(x))

    out, prof = buckling_observables(_Sol())  # type: ignore[arg-type]
    assert math.isnan(out["eps_c"]) and out["n_modes_found"] == 0.0 and prof["eigenvalues"].size == 0


def test_child_after_a_threaded_solve_in_the_parent() -> None:
    """Regression: with "fork", a child started after a dmesh tension-field solve in the parent (CHOLMOD's
    OpenMP pool, when installed) hung until killed; the default start method must not."""
    from solvers import get_solver
    from solvers.api import Resolution

    # ci 0 (≈ 3 s): measured to hang a forked child afterwards (ci −1 did not)
    get_solver("dmesh").solve(Scene(state="tension_field"), Resolution("ci", 0))
    ex = E.Extreme("nu0", Scene(state="tension_field", nu=0.0), -2, "x")
    row = E.run_extreme(ex, "dmesh", timeout=60)
    assert row["outcome"] == "ok", row


def test_uniaxial_contraction_closed_form() -> None:
    """The Saint-Venant reference of planar_long: νT̃ in small strain; for the Green–Lagrange strip the
    series Δ̃ = ν(T − T²) + ν²T²/2 + O(T³) (from E√(1+2E) = T and Δ̃ = 1 − √(1 − 2νE))."""
    import pytest

    nu = 0.4
    assert E.uniaxial_contraction(0.01, nu, True) == pytest.approx(0.004, rel=1e-15)
    for T in (1e-4, 1e-3, 3e-3):
        series = nu * (T - T**2) + 0.5 * nu**2 * T**2
        assert E.uniaxial_contraction(T, nu, False) == pytest.approx(series, abs=5 * T**3)
    # the Green–Lagrange strip contracts less than νT̃ at the paper's load (≈ −0.8 % at T̃ = 0.01)
    assert 0.990 < E.uniaxial_contraction(0.01, nu, False) / (nu * 0.01) < 0.994


def test_child_exits_when_its_parent_is_killed(tmp_path) -> None:
    """SIGKILL of the process running an extreme scene leaves no child solving on (issue 12: orphans)."""
    import os
    import signal
    import subprocess
    import sys
    import textwrap
    from pathlib import Path

    pidfile = tmp_path / "child.pid"
    script = tmp_path / "parent.py"
    script.write_text(textwrap.dedent(f"""
        import os, sys, time
        sys.path.insert(0, {str(Path(__file__).resolve().parents[2])!r})
        from repro import extremes as E
        from solvers.api import Scene
        from tests.repro.fakes import FakeSolver

        class Hang(FakeSolver):
            def solve(self, scene, resolution):
                open({str(pidfile)!r}, "w").write(str(os.getpid()))
                time.sleep(120)

        E.get_solver = lambda name: Hang()
        E.run_extreme(E.Extreme("hang", Scene(), 0, "x"), "fem", timeout=300, start_method="fork")
    """))
    parent = subprocess.Popen([sys.executable, str(script)])
    deadline = time.time() + 60
    while not pidfile.exists() and time.time() < deadline:
        time.sleep(0.05)
    child = int(pidfile.read_text())
    parent.send_signal(signal.SIGKILL)
    parent.wait()
    deadline = time.time() + 10
    alive = True
    while alive and time.time() < deadline:
        try:  # a zombie (exited, not yet reaped by whoever adopted it) counts as gone
            alive = "State:\tZ" not in Path(f"/proc/{child}/status").read_text()
            time.sleep(0.1)
        except FileNotFoundError:
            alive = False
    if alive:
        os.kill(child, signal.SIGKILL)
    assert not alive, "the extreme scene's child outlived its killed parent"


def _fake_row(ex, solver, outcome="ok"):  # type: ignore[no-untyped-def]
    return {"extreme": ex.id, "solver": solver, "state": ex.scene.state, "level": ex.level,
            "expectation": "", "outcome": outcome, "detail": "", "wall_time": 0.2}


def test_concurrent_extremes_run_jobs_at_a_time_and_keep_their_order(monkeypatch, tmp_path) -> None:
    import threading

    from repro.results import Store

    lock, running, peak = threading.Lock(), [0], [0]

    def fake(ex, solver, tier="ci", timeout=None):  # type: ignore[no-untyped-def]
        with lock:
            running[0] += 1
            peak[0] = max(peak[0], running[0])
        time.sleep(0.2 if ex.id == "planar_nu_zero" else 0.05)  # the first pair finishes last
        with lock:
            running[0] -= 1
        return _fake_row(ex, solver)

    monkeypatch.setattr(E, "run_extreme", fake)
    only = "planar_nu_zero or planar_square or planar_long"
    st = Store(tmp_path / "ci")
    rows = E.run_extremes("ci", ("fem", "dmesh"), 30.0, only, store=st, jobs=2)
    want = [(ex.id, s) for ex, s in E.select_extremes(("fem", "dmesh"), only)]
    assert list(zip(rows.extreme, rows.solver)) == want and len(want) == 6
    assert peak[0] == 2  # two at once, never more
    assert set(zip(st.table("extremes").extreme, st.table("extremes").solver)) == set(want)
    try:
        E.run_extremes("ci", ("fem",), 30.0, only, jobs=0)
    except ValueError as exc:
        assert "jobs must be an integer >= 1" in str(exc)
    else:
        raise AssertionError("jobs=0 was accepted")


def test_concurrent_extremes_interrupted_kill_the_running_children(monkeypatch, tmp_path) -> None:
    import threading

    from repro.results import Store

    class Child:
        def __init__(self) -> None:
            self.killed = threading.Event()

        def kill(self) -> None:
            self.killed.set()

    children: list[Child] = []

    def fake(ex, solver, tier="ci", timeout=None):  # type: ignore[no-untyped-def]
        if ex.id == "planar_square":
            time.sleep(0.1)
            raise KeyboardInterrupt
        if ex.id == "planar_long":  # a long solve, still running at the interrupt
            child = Child()
            children.append(child)
            E._RUNNING.add(child)
            try:
                assert child.killed.wait(20), "the running child was not killed"
            finally:
                E._RUNNING.discard(child)
            return _fake_row(ex, solver, "error")
        return _fake_row(ex, solver)

    monkeypatch.setattr(E, "run_extreme", fake)
    st = Store(tmp_path / "ci")
    t0 = time.perf_counter()
    try:
        E.run_extremes("ci", ("fem",), 30.0, "planar_nu_zero or planar_square or planar_long", store=st,
                       jobs=3)
    except KeyboardInterrupt:
        pass
    else:
        raise AssertionError("the interrupt was swallowed")
    assert time.perf_counter() - t0 < 10
    assert len(children) == 1 and children[0].killed.is_set()
    assert list(st.table("extremes").extreme) == ["planar_nu_zero"]  # finished; the killed one is not stored
