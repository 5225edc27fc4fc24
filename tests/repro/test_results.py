"""Results on disk: atomic writes, truncation detected, failures isolated, kill-and-resume."""

import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest

from repro import run as R
from repro import verdict as V
from repro.claims import by_id
from repro.results import ResultsCorrupt, Store, atomic_write_bytes
from tests.repro.fakes import FakeSolver

ROOT = Path(__file__).resolve().parents[2]


def test_store_roundtrip(tmp_path):
    st = Store(tmp_path)
    st.put({"key": "a", "x": 1.0}, {"s": np.arange(3.0)})
    st.put({"key": "b", "x": 2.0})
    st2 = Store(tmp_path)
    assert st2.get("a")["x"] == 1.0 and st2.get("b")["x"] == 2.0
    assert np.array_equal(st2.profiles("a")["s"], np.arange(3.0))


def test_truncated_table_is_detected(tmp_path):
    st = Store(tmp_path)
    for k in "abc":
        st.put({"key": k, "x": 1.0})
    data = st.obs_path.read_bytes()
    st.obs_path.write_bytes(data[: len(data) // 2])
    with pytest.raises(ResultsCorrupt, match="checksum"):
        Store(tmp_path)


def test_atomic_write_keeps_old_file_on_failure(tmp_path, monkeypatch):
    p = tmp_path / "f.txt"
    atomic_write_bytes(p, b"old")

    def boom(*a, **k):
        raise OSError("disk full (simulated)")

    monkeypatch.setattr(os, "replace", boom)
    with pytest.raises(OSError):
        atomic_write_bytes(p, b"new")
    assert p.read_bytes() == b"old"
    assert [f.name for f in tmp_path.iterdir()] == ["f.txt"]  # no temporary left behind


def _use_fake(monkeypatch, fake):
    monkeypatch.setattr(R, "get_solver", lambda name: fake)
    # the version hashes the solver sources; pin it so that edits elsewhere cannot change it mid-test
    monkeypatch.setattr(R, "code_version", lambda solver=None: "pinned")


def test_failure_in_one_scene_is_isolated(tmp_path, monkeypatch):
    fake = FakeSolver(fail_T=1e-3)
    _use_fake(monkeypatch, fake)
    c = by_id("plane_linear_in_load")
    store = Store(tmp_path)
    jobs = R.jobs_for([c], ["fem"], "ci")
    R.run_jobs(store, jobs, quiet=True)
    rows = store.observations()
    assert len(rows) == len(jobs) == 9
    assert set(rows[rows["T"] == 1e-3].status) == {"error"}
    assert set(rows[rows["T"] != 1e-3].status) == {"ok"}
    res = R.evaluate(c, "fem", store, "ci")
    assert res.verdict == V.INCONCLUSIVE and "Singular matrix" in res.reason
    ok = R.evaluate(by_id("plane_poisson_contraction"), "fem", store, "ci")
    assert ok.verdict != V.INCONCLUSIVE or "solve failed" not in ok.reason


def test_unconverged_solve_is_inconclusive(tmp_path, monkeypatch):
    _use_fake(monkeypatch, FakeSolver(unconverged_T=0.01))
    c = by_id("plane_poisson_contraction")
    store = Store(tmp_path)
    R.run_jobs(store, R.jobs_for([c], ["fem"], "ci"), quiet=True)
    res = R.evaluate(c, "fem", store, "ci")
    assert res.verdict == V.INCONCLUSIVE and "not converged" in res.reason


def test_missing_state_is_skipped_not_passed(tmp_path, monkeypatch):
    _use_fake(monkeypatch, FakeSolver())
    res = R.evaluate(by_id("threshold_eps_c"), "fem", Store(tmp_path), "ci")
    assert res.verdict == V.SKIPPED and "not runnable yet: needs buckling" in res.reason


def test_rerun_reuses_finished_rows(tmp_path, monkeypatch):
    fake = FakeSolver()
    _use_fake(monkeypatch, fake)
    jobs = R.jobs_for([by_id("plane_linear_in_load")], ["fem"], "ci")
    R.run_jobs(Store(tmp_path), jobs, quiet=True)
    n = fake.calls
    R.run_jobs(Store(tmp_path), jobs, quiet=True)
    assert fake.calls == n == len(jobs)


def test_kill_and_resume(tmp_path):
    """SIGKILL a sweep half-way; the rerun recomputes only what had not finished, and loses nothing."""
    markers = tmp_path / "markers"
    markers.mkdir()
    script = tmp_path / "sweep.py"
    script.write_text(textwrap.dedent(f"""
        import sys; sys.path.insert(0, {str(ROOT)!r})
        from repro import run as R
        from repro.claims import by_id
        from repro.results import Store
        from tests.repro.fakes import FakeSolver
        fake = FakeSolver(delay=0.3, marker_dir={str(markers)!r})
        R.get_solver = lambda name: fake
        R.code_version = lambda solver=None: "pinned"
        R.run_jobs(Store({str(tmp_path / 'res')!r}), R.jobs_for([by_id("plane_linear_in_load")], ["fem"], "ci"), quiet=True)
    """))
    proc = subprocess.Popen([sys.executable, str(script)], cwd=ROOT)
    deadline = time.time() + 60
    while len(list(markers.iterdir())) < 4 and time.time() < deadline:
        time.sleep(0.05)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    finished_before = len(Store(tmp_path / "res").observations())  # must load: never a corrupt table
    assert 3 <= finished_before < 9
    from repro import run as R2

    fake = FakeSolver()
    orig = R2.get_solver, R2.code_version
    R2.get_solver, R2.code_version = (lambda name: fake), (lambda solver=None: "pinned")
    try:
        store = Store(tmp_path / "res")
        R2.run_jobs(store, R2.jobs_for([by_id("plane_linear_in_load")], ["fem"], "ci"), quiet=True)
    finally:
        R2.get_solver, R2.code_version = orig
    assert fake.calls == 9 - finished_before
    assert len(store.observations()) == 9
