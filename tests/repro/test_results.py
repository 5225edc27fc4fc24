"""Results on disk: atomic writes, truncation detected, failures isolated, kill-and-resume."""

import os
import shutil
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from repro import run as R
from repro import verdict as V
from repro.claims import by_id
from repro.results import ResultsCorrupt, Store, TierMismatch, atomic_write_bytes
from tests.repro.fakes import FakeSolver

ROOT = Path(__file__).resolve().parents[2]


def test_store_roundtrip(tmp_path):
    st = Store(tmp_path / "ci")
    st.put({"key": "a", "x": 1.0}, {"s": np.arange(3.0)})
    st.put({"key": "b", "x": 2.0})
    st2 = Store(tmp_path / "ci")
    assert st2.get("a")["x"] == 1.0 and st2.get("b")["x"] == 2.0
    assert np.array_equal(st2.profiles("a")["s"], np.arange(3.0))


def test_truncated_table_is_detected(tmp_path):
    st = Store(tmp_path / "ci")
    for k in "abc":
        st.put({"key": k, "x": 1.0})
    data = st.obs_path.read_bytes()
    st.obs_path.write_bytes(data[: len(data) // 2])
    with pytest.raises(ResultsCorrupt, match="checksum"):
        Store(tmp_path / "ci")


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
    from repro import evaluate, observe_job, plan, versions

    for mod in (R, plan, observe_job, evaluate):
        monkeypatch.setattr(mod, "get_solver", lambda name: fake)
    # the version hashes the solver sources; pin it so that edits elsewhere cannot change it mid-test
    monkeypatch.setattr(versions, "code_version", lambda solver=None: "pinned")


def test_failure_in_one_scene_is_isolated(tmp_path, monkeypatch):
    fake = FakeSolver(fail_T=1e-3)
    _use_fake(monkeypatch, fake)
    c = by_id("plane_linear_in_load")
    store = Store(tmp_path / "ci")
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
    store = Store(tmp_path / "ci")
    R.run_jobs(store, R.jobs_for([c], ["fem"], "ci"), quiet=True)
    res = R.evaluate(c, "fem", store, "ci")
    assert res.verdict == V.INCONCLUSIVE and "not converged" in res.reason


def test_missing_state_is_skipped_not_passed(tmp_path, monkeypatch):
    _use_fake(monkeypatch, FakeSolver())
    res = R.evaluate(by_id("threshold_eps_c"), "fem", Store(tmp_path / "ci"), "ci")
    assert res.verdict == V.SKIPPED and "not runnable yet: needs buckling" in res.reason


def test_rerun_reuses_finished_rows(tmp_path, monkeypatch):
    fake = FakeSolver()
    _use_fake(monkeypatch, fake)
    jobs = R.jobs_for([by_id("plane_linear_in_load")], ["fem"], "ci")
    R.run_jobs(Store(tmp_path / "ci"), jobs, quiet=True)
    n = fake.calls
    R.run_jobs(Store(tmp_path / "ci"), jobs, quiet=True)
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
        from repro import evaluate, observe_job, plan, versions
        for mod in (R, plan, observe_job, evaluate):
            mod.get_solver = lambda name: fake
        versions.code_version = lambda solver=None: "pinned"
        R.run_jobs(Store({str(tmp_path / 'res' / 'ci')!r}),
                   R.jobs_for([by_id("plane_linear_in_load")], ["fem"], "ci"), quiet=True)
    """))
    proc = subprocess.Popen([sys.executable, str(script)], cwd=ROOT)
    deadline = time.time() + 60
    while len(list(markers.iterdir())) < 4 and time.time() < deadline:
        time.sleep(0.05)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    finished_before = len(Store(tmp_path / "res" / "ci").observations())  # must load: never a corrupt table
    assert 3 <= finished_before < 9
    # A solve the kill caught between keeping its solution and writing its row is re-observed, not
    # re-solved: the finished work is the solutions on disk (at least one per finished row).
    solved_before = len(list((tmp_path / "res" / "ci" / "solutions").glob("*.sol")))
    assert finished_before <= solved_before < 9
    from repro import run as R2

    fake = FakeSolver()
    from repro import evaluate, observe_job, plan, versions

    mods = (R2, plan, observe_job, evaluate)
    orig = [(m, m.__dict__.get("get_solver")) for m in mods]
    orig_version = versions.code_version
    for m in mods:
        m.get_solver = lambda name: fake
    versions.code_version = lambda solver=None: "pinned"
    try:
        store = Store(tmp_path / "res" / "ci")
        R2.run_jobs(store, R2.jobs_for([by_id("plane_linear_in_load")], ["fem"], "ci"), quiet=True)
    finally:
        for m, gs in orig:
            m.get_solver = gs
        versions.code_version = orig_version
    assert fake.calls == 9 - solved_before
    assert len(store.observations()) == 9


# -- tiers, upserts, provenance, permissions, damaged profiles ---------------------------------------

def test_tier_is_inferred_or_refused(tmp_path):
    assert Store(tmp_path / "standard").tier == "standard"
    assert Store(tmp_path / "x", tier="paper").tier == "paper"
    with pytest.raises(ValueError, match="cannot tell the tier"):
        Store(tmp_path / "x")


def test_rows_are_stamped_with_the_tier(tmp_path):
    st = Store(tmp_path / "ci")
    st.put({"key": "a", "x": 1.0})
    st.write_claims(pd.DataFrame([{"claim": "c", "solver": "fem", "verdict": "PASS"}]))
    again = Store(tmp_path / "ci")
    assert again.get("a")["tier"] == "ci"
    assert list(again.claims().tier) == ["ci"]


def test_row_of_another_tier_is_refused_on_write(tmp_path):
    st = Store(tmp_path / "standard")
    with pytest.raises(TierMismatch, match=r"tier 'ci'.*observations.csv.*'standard'"):
        st.put({"key": "a", "tier": "ci"})
    with pytest.raises(TierMismatch, match="claims.csv"):
        st.write_claims(pd.DataFrame([{"claim": "c", "solver": "fem", "tier": "ci"}]))
    assert not st.obs_path.exists() and not st.claims_path.exists()


def test_tables_copied_from_another_tier_are_refused_on_read(tmp_path):
    ci = Store(tmp_path / "ci")
    ci.put({"key": "a", "x": 1.0})
    ci.write_claims(pd.DataFrame([{"claim": "c", "solver": "fem", "verdict": "PASS"}]))
    (tmp_path / "standard").mkdir()
    shutil.copy(ci.claims_path, tmp_path / "standard" / "claims.csv")
    st = Store(tmp_path / "standard")  # observations are fine (there are none)
    with pytest.raises(TierMismatch, match=r"standard/claims.csv holds rows of tier 'ci'.*tier 'standard'"):
        st.claims()
    shutil.copy(ci.obs_path, tmp_path / "standard" / "observations.csv")
    with pytest.raises(TierMismatch, match="observations.csv"):
        Store(tmp_path / "standard")


def test_write_claims_merges_by_claim_and_solver(tmp_path):
    st = Store(tmp_path / "ci")
    st.write_claims(pd.DataFrame([{"claim": "a", "solver": "fem", "verdict": "PASS"},
                                  {"claim": "a", "solver": "dmesh", "verdict": "FAIL"}]))
    st.write_claims(pd.DataFrame([{"claim": "a", "solver": "fem", "verdict": "FAIL"},
                                  {"claim": "b", "solver": "fem", "verdict": "PASS"}]))
    got = {(r.claim, r.solver): r.verdict for r in Store(tmp_path / "ci").claims().itertuples()}
    assert got == {("a", "fem"): "FAIL", ("a", "dmesh"): "FAIL", ("b", "fem"): "PASS"}


def test_upsert_keys_compare_across_csv_round_trips(tmp_path):
    """level 1 read back from CSV (int64, or float when a column has NaN) matches np.int64(1) and 1.0."""
    st = Store(tmp_path / "ci")
    keys = ("solver", "state", "observable", "level")
    st.upsert("work_precision", pd.DataFrame([{"solver": "fem", "state": "planar", "observable": "U",
                                               "level": 1, "v": 1.0},
                                              {"solver": "dmesh", "state": "planar", "observable": "U",
                                               "level": np.nan, "v": 2.0}]), keys)
    st.upsert("work_precision", pd.DataFrame([{"solver": "fem", "state": "planar", "observable": "U",
                                               "level": np.int64(1), "v": 3.0}]), keys)
    wp = Store(tmp_path / "ci").table("work_precision")
    assert sorted(wp.v) == [2.0, 3.0]


def test_get_sees_rows_other_stores_wrote(tmp_path):
    a, b = Store(tmp_path / "ci"), Store(tmp_path / "ci")
    a.put({"key": "x", "v": 1.0})
    assert b.get("x")["v"] == 1.0
    b.put({"key": "y", "v": 2.0})  # b merges into what a wrote: nothing lost
    assert a.get("y")["v"] == 2.0
    assert set(Store(tmp_path / "ci").observations(latest=False).key) == {"x", "y"}


def test_check_provenance_names_stale_and_unlabelled_rows(tmp_path):
    st = Store(tmp_path / "ci")
    st.put({"key": "k1", "solver": "fem", "state": "planar", "level": 0, "code_version": "old"})
    st.put({"key": "k2", "solver": "dmesh", "state": "planar", "level": 0, "code_version": "d1"})
    st.write_claims(pd.DataFrame([{"claim": "a", "solver": "fem", "code_version": "f1"},
                                  {"claim": "b", "solver": "fem", "code_version": "old"}]))
    # a table written before tiers and versions were recorded
    from repro.results import _write_table

    _write_table(st.path("extremes"), pd.DataFrame([{"extreme": "e", "solver": "fem", "outcome": "ok"}]))
    warnings = st.check_provenance({"fem": "f1", "dmesh": "d1"})
    text = "\n".join(warnings)
    assert "observations.csv: 1 fem rows computed by code version old, not the current f1" in text
    assert "claims.csv: 1 fem rows computed by code version old" in text
    assert "extremes.csv: 1 rows record no tier" in text
    assert "extremes.csv: 1 fem rows record no code version" in text
    assert "dmesh" not in text and len(warnings) == 4
    assert Store(tmp_path / "ci").check_provenance() == [w for w in warnings if "no tier" in w]


def test_files_get_the_usual_permissions(tmp_path):
    old = os.umask(0o022)
    try:
        st = Store(tmp_path / "ci")
        st.put({"key": "a"}, {"p": np.zeros(2)})
    finally:
        os.umask(old)
    assert st.obs_path.stat().st_mode & 0o777 == 0o644
    assert (st.root / "profiles" / "a.npz").stat().st_mode & 0o777 == 0o644


def test_full_disk_names_the_file_and_keeps_the_table(tmp_path, monkeypatch):
    import errno

    st = Store(tmp_path / "ci")
    st.put({"key": "a"})
    real_fsync = os.fsync

    def full(fd):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(os, "fsync", full)
    with pytest.raises(OSError) as info:
        st.put({"key": "b"})
    monkeypatch.setattr(os, "fsync", real_fsync)
    assert info.value.errno == errno.ENOSPC and info.value.filename == str(st.obs_path)
    assert list(Store(tmp_path / "ci").observations(latest=False).key) == ["a"]
    assert sorted(f.name for f in st.root.iterdir()) == [".lock", "observations.csv"]


def test_damaged_profile_is_named_and_can_be_discarded(tmp_path):
    st = Store(tmp_path / "ci")
    st.put({"key": "a"}, {"p": np.arange(1000.0)})
    path = st.root / "profiles" / "a.npz"
    path.write_bytes(path.read_bytes()[:50])
    with pytest.raises(ResultsCorrupt, match="a.npz is damaged"):
        st.profiles("a")
    st.discard("a")
    assert st.get("a") is None and not path.exists() and st.profiles("a") == {}


def test_check_writable(tmp_path):
    from repro.results import ResultsFolderError

    (tmp_path / "afile").write_text("x")
    with pytest.raises(ResultsFolderError, match="afile is a file, not a folder"):
        Store(tmp_path / "afile" / "ci").check_writable()
    Store(tmp_path / "new" / "ci").check_writable()
    assert (tmp_path / "new" / "ci").is_dir()
    if os.geteuid() != 0:  # root writes into read-only folders
        ro = tmp_path / "ro"
        ro.mkdir()
        ro.chmod(0o555)
        with pytest.raises(ResultsFolderError, match="cannot write into results folder"):
            Store(ro / "ci").check_writable()
