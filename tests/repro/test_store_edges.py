"""The results store's edges (issue 22): a store of one state renders, rows of the format before tiers,
deleted or damaged profiles, a timeout never replaces a stored result, stray files, a held lock,
--results/--out mistakes, atomic figures and the temporary files a kill leaves.  Small synthetic stores
only (``tests/repro/test_figures.build_fixture_store``, ``FakeSolver``): no real solve."""

from __future__ import annotations

import errno
import fcntl
import os
import threading
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from repro import cli
from repro.archive import FolderLock, write_table
from repro.plan import Job
from repro.results import ResultsCorrupt, Store, TierMismatch, key_tier
from solvers.api import Resolution, Scene

STATES = ("planar", "buckling", "tension_field", "wrinkled")


def _err(capsys) -> str:  # type: ignore[no-untyped-def]
    return capsys.readouterr().err.strip()


def _as_a_real_run_writes(store: Store) -> Store:
    """The fixture store's observations without the columns no stored state has: what a run of a subset
    writes (the fixture fills every observable of every row, NaN where its state has none)."""
    obs = store.observations(latest=False).dropna(axis=1, how="all")
    write_table(store.obs_path, obs)
    return Store(store.root)


def _one_state_store(tmp_path: Path, states: tuple[str, ...], claims: bool = False) -> Store:
    pytest.importorskip("matplotlib")
    from tests.repro.test_figures import build_fixture_store

    return _as_a_real_run_writes(build_fixture_store(tmp_path, states=states, with_claims=claims))


# -- 1. a store of a subset of the states renders ------------------------------------------------------
@pytest.mark.parametrize("state", STATES)
def test_every_study_of_the_report_takes_a_store_of_one_state(state, tmp_path):
    from repro import studies

    obs = _one_state_store(tmp_path, (state,)).observations()
    assert "U" not in obs or state != "buckling"  # the case that crashed: buckling rows have no U
    for solver in ("fem", "dmesh"):
        from repro.branches import study_scenes

        for sc in study_scenes("ci"):
            assert studies.branch_minima(obs, "ci", solver, sc.eps) is None  # no extra starts stored
    studies.branch_summary(obs, "ci", ("fem", "dmesh"))
    studies.branch_rows(obs, "ci", ("fem", "dmesh"))
    studies.gl_departure(obs)
    studies.tft_cross_check(obs)
    studies.wrinkled_cross_check(obs)
    for st in STATES:
        studies.resolution_study(obs, st)


def test_report_of_a_store_holding_only_buckling_rows(tmp_path, capsys):
    """`run -k "fem and threshold_eps_c" --report` in an empty folder: the store holds buckling rows and
    one claim; the report exited 1 with AttributeError: 'DataFrame' object has no attribute 'U'."""
    store = _one_state_store(tmp_path, ("buckling",), claims=True)
    claims = store.claims()
    store.write_table("claims", claims[(claims.claim == "threshold_eps_c") & (claims.solver == "fem")])
    rc = cli.main(["report", "--results", str(tmp_path), "--out", str(tmp_path / "report")])
    assert rc == 0, _err(capsys)
    md = (tmp_path / "report" / "report.md").read_text()
    assert "threshold_eps_c" in md and "Buckling" in md


# -- 2. rows without a tier column (the format before tiers were recorded) -----------------------------
def _old_rows(tier: str, n: int = 3) -> pd.DataFrame:
    """Observation rows as written before tiers were recorded: no tier column, keys naming the tier."""
    sc = Scene(state="planar")
    rows = []
    for lv in range(-n + 1, 1):
        res = Resolution(tier, lv)
        rows.append({"key": Job("fem", sc, res).key("v0"), "solver": "fem", "state": "planar", "L": sc.L,
                     "nu": sc.nu, "T": sc.T, "eps": sc.eps, "level": lv, "status": "ok", "converged": True,
                     "n_triangles": res.n_triangles(sc.L), "x_star_mid": 0.45, "code_version": "v0"})
    return pd.DataFrame(rows)


def test_the_tier_is_read_from_the_row_key():
    sc = Scene(state="planar")
    assert key_tier(Job("dmesh", sc, Resolution("standard", -1)).key("abc")) == "standard"
    assert key_tier(Job("fem", sc, Resolution("ci", 2)).key("abc")) == "ci"
    assert key_tier(Job("fem", sc, Resolution.budget(5000)).key("abc")) is None  # a fixed budget
    assert key_tier("a") is None


def test_old_rows_of_another_tier_are_refused(tmp_path, capsys):
    """ci rows without a tier column in results/standard were read as standard (the resolution study
    then interleaved ci and standard meshes); their keys say ci: refused, exit 3, naming the file."""
    (tmp_path / "standard").mkdir()
    write_table(tmp_path / "standard" / "observations.csv", _old_rows("ci"))
    with pytest.raises(TierMismatch, match=r"observations.csv holds rows of tier 'ci' \(3 rows\) \(rows "
                                           r"without a tier column: their keys name it\).*'standard'"):
        Store(tmp_path / "standard")
    assert cli.main(["report", "--tier", "standard", "--results", str(tmp_path)]) == cli.EXIT_RESULTS
    err = _err(capsys)
    assert "\n" not in err and "tier 'ci'" in err and "Move it back to results/<its tier>/" in err
    mixed = pd.concat([_old_rows("standard").assign(tier="standard"), _old_rows("ci")])
    write_table(tmp_path / "standard" / "observations.csv", mixed)
    with pytest.raises(TierMismatch, match="or those 3 rows"):
        Store(tmp_path / "standard")


def test_old_rows_of_this_tier_are_read_as_it_and_restamped_by_the_next_write(tmp_path):
    (tmp_path / "ci").mkdir()
    write_table(tmp_path / "ci" / "observations.csv", _old_rows("ci"))
    st = Store(tmp_path / "ci")
    assert set(st.observations().tier) == {"ci"}
    assert st.check_provenance() == []  # their tier is known, not assumed
    st.put({"key": "new", "solver": "fem"})
    on_disk = pd.read_csv(st.obs_path, comment="#")
    assert on_disk.tier.notna().all() and set(on_disk.tier) == {"ci"}  # the restamp is real


def test_old_rows_whose_keys_name_no_tier_are_warned_about_with_a_real_remedy(tmp_path):
    (tmp_path / "ci").mkdir()
    rows = _old_rows("ci").assign(key=lambda d: [f"fem-x{i}" for i in range(len(d))])
    write_table(tmp_path / "ci" / "observations.csv", rows)
    write_table(tmp_path / "ci" / "claims.csv",
                pd.DataFrame([{"claim": "c", "solver": "fem", "verdict": "PASS"}]))
    st = Store(tmp_path / "ci")
    text = "\n".join(st.check_provenance())
    assert "observations.csv: 3 rows record no tier and their keys name none" in text
    assert "claims.csv: 1 rows record no tier" in text and "it replaces them" in text
    st.write_claims(pd.DataFrame([{"claim": "c", "solver": "fem", "verdict": "PASS"}]))  # what run does
    assert not any("claims.csv" in w for w in Store(tmp_path / "ci").check_provenance())


# -- 3. deleted or damaged profiles -------------------------------------------------------------------
def test_a_deleted_or_damaged_profile_is_named_and_not_reused(tmp_path):
    st = Store(tmp_path / "ci")
    st.put({"key": "a", "status": "ok"}, {"p": np.arange(100.0)})
    st.put({"key": "b", "status": "error"})  # a row without profiles has nothing to miss
    path = st.root / "profiles" / "a.npz"
    assert st.profile_problem("a") is None and st.reusable("a") is not None and st.reusable("b") is not None
    good = path.read_bytes()
    path.unlink()
    assert "a.npz is missing" in st.profile_problem("a") and st.reusable("a") is None
    with pytest.raises(ResultsCorrupt, match=r"a.npz is missing.*recomputes this row's profiles"):
        st.profiles("a")
    path.write_bytes(good[:-30] + b"\0" * 30)
    assert "damaged" in st.profile_problem("a")
    with pytest.raises(ResultsCorrupt, match="a.npz is damaged"):
        st.profiles("a")
    path.write_bytes(good)
    assert st.profiles("a")["p"][-1] == 99.0


def test_an_old_row_without_a_digest_is_checked_by_reading_its_profiles(tmp_path):
    st = Store(tmp_path / "ci")
    st.put({"key": "a", "status": "ok"}, {"p": np.arange(100.0)})
    write_table(st.obs_path, st.observations().drop(columns="profiles_sha256"))
    st = Store(tmp_path / "ci")
    assert st.profile_problem("a") is None
    path = st.root / "profiles" / "a.npz"
    path.write_bytes(path.read_bytes()[:40])
    assert "damaged" in st.profile_problem("a")
    path.unlink()
    assert "missing" in st.profile_problem("a")


def test_run_recomputes_a_deleted_or_damaged_profile(tmp_path, monkeypatch):
    from repro import run as R
    from repro.claims import by_id
    from tests.repro.fakes import FakeSolver
    from tests.repro.test_results import _use_fake

    _use_fake(monkeypatch, FakeSolver())
    jobs = R.jobs_for([by_id("plane_linear_in_load")], ["fem"], "ci")
    R.run_jobs(Store(tmp_path / "ci"), jobs, quiet=True)
    st = Store(tmp_path / "ci")
    keys = list(st.observations().key)
    first, second = (st.root / "profiles" / f"{k}.npz" for k in keys[:2])
    want = first.read_bytes()
    first.unlink()
    second.write_bytes(second.read_bytes()[:100])
    R.run_jobs(Store(tmp_path / "ci"), jobs, quiet=True)
    st = Store(tmp_path / "ci")
    assert first.read_bytes() == want and all(st.profile_problem(k) is None for k in keys)


def test_report_says_which_figure_is_missing_and_why(tmp_path):
    from repro.report import build_report
    from tests.repro.test_figures import build_fixture_store

    pytest.importorskip("matplotlib")
    st = build_fixture_store(tmp_path, states=("planar",), with_claims=False)
    from paper_figures._common import default_rows

    key = default_rows(st, "planar").key.iloc[0]
    (st.root / "profiles" / f"{key}.npz").unlink()
    md, _ = build_report(st, tmp_path / "out", "ci")
    text = md.read_text()
    assert f"figure fig_planar_profiles not drawn: {st.root}/profiles/{key}.npz is missing" in text
    assert "fig_planar_profiles" in (tmp_path / "out" / "report.html").read_text()


# -- 4. a worse outcome never replaces a better stored one --------------------------------------------
def test_extremes_timeout_does_not_replace_a_stored_ok(tmp_path, monkeypatch):
    import repro.versions
    from repro import extremes as E

    outcome = {"value": "ok"}

    def fake(ex, solver, tier, timeout):
        return {"extreme": ex.id, "solver": solver, "state": ex.scene.state, "level": ex.level,
                "expectation": "", "outcome": outcome["value"], "detail": f"limit {timeout}",
                "wall_time": 0.01}

    monkeypatch.setattr(E, "run_extreme", fake)
    version = {"value": "v1"}
    monkeypatch.setattr(repro.versions, "code_version", lambda solver=None: version["value"])
    st = Store(tmp_path / "ci")
    E.run_extremes("ci", ("fem",), 60.0, "planar_nu_zero", store=st)
    outcome["value"] = "timeout"
    rows = E.run_extremes("ci", ("fem",), 0.01, "planar_nu_zero", store=st)
    stored = Store(tmp_path / "ci").table("extremes")
    assert list(stored.outcome) == ["ok"] and list(rows.outcome) == ["ok"]
    assert "this run: timeout" in rows.detail.iloc[0]
    version["value"] = "v2"  # new code: its outcome is the one that counts, whatever it is
    E.run_extremes("ci", ("fem",), 0.01, "planar_nu_zero", store=st)
    assert list(Store(tmp_path / "ci").table("extremes").outcome) == ["timeout"]
    assert E.keep_stored({"outcome": "ok", "code_version": "a"}, {"outcome": "error", "code_version": "a"})
    assert not E.keep_stored({"outcome": "timeout", "code_version": "a"}, {"outcome": "wrong",
                                                                           "code_version": "a"})


# -- 5. stray files, 9. the smallest remedy ----------------------------------------------------------
def test_a_stray_csv_is_not_the_stores(tmp_path):
    st = Store(tmp_path / "ci")
    st.put({"key": "a"})
    (st.root / "notes.csv").write_text("my,notes\n1,2\n")
    (st.root / "claims.old.csv").write_text("truncated")
    assert Store(tmp_path / "ci").verify() == ["observations"]


def test_a_damaged_table_advises_moving_that_file_only(tmp_path, capsys):
    st = Store(tmp_path / "ci")
    st.write_claims(pd.DataFrame([{"claim": "c", "solver": "fem", "verdict": "PASS"}]))
    st.put({"key": "a"})
    st.claims_path.write_bytes(st.claims_path.read_bytes()[:-5])
    assert cli.main(["report", "--results", str(tmp_path)]) == cli.EXIT_RESULTS
    err = _err(capsys)
    assert "claims.csv does not match its checksum line" in err and "Move this one file aside" in err
    assert "delete the folder" not in err and "re-evaluates the claims" in err


# -- 6. a held lock says who holds it ------------------------------------------------------------------
def test_a_held_lock_says_who_holds_it_and_for_how_long(tmp_path, monkeypatch):
    monkeypatch.setattr(FolderLock, "report_every", 0.2)
    st = Store(tmp_path / "ci")
    st.put({"key": "a"})
    held, release = threading.Event(), threading.Event()

    def hold() -> None:
        with FolderLock(st.root / ".lock"):
            held.set()
            release.wait(5)

    t = threading.Thread(target=hold)
    t.start()
    held.wait(5)
    said: list[str] = []
    threading.Timer(0.7, release.set).start()
    t0 = time.monotonic()
    with FolderLock(st.root / ".lock", report=said.append):
        waited = time.monotonic() - t0
    t.join()
    assert waited >= 0.6 and len(said) >= 2
    assert f"held by pid={os.getpid()} host={os.uname().nodename}" in said[0] and "waited 0 s" in said[0]
    assert ".lock" in said[0] and "since=" in said[0]


# -- 7. --results names the tier folder itself ------------------------------------------------------
def test_results_naming_the_tier_folder_is_used_as_it_is(tmp_path, capsys):
    st = _one_state_store(tmp_path, ("planar",))
    out = tmp_path / "report"
    assert cli.main(["report", "--results", str(st.root), "--out", str(out)]) == 0, _err(capsys)
    assert not (st.root / "ci").exists() and (out / "report.md").exists()
    args = cli._parser().parse_args(["run", "--results", str(tmp_path / "fresh" / "ci")])
    cli._resolve_results(args)
    assert Path(args.results) / args.tier == tmp_path / "fresh" / "ci"  # never results/ci/ci
    assert cli.main(["report", "--results", str(tmp_path / "standard"), "--tier", "ci"]) == cli.EXIT_RESULTS
    err = _err(capsys)
    assert "is the folder of tier 'standard'" in err and "--tier is 'ci'" in err


# -- 8. export on an empty store ----------------------------------------------------------------------
def test_export_on_an_empty_store_says_so(tmp_path, capsys):
    pytest.importorskip("meshio")
    Store(tmp_path / "ci").check_writable()
    assert cli.main(["export", "--results", str(tmp_path), "--out", str(tmp_path / "f")]) == cli.EXIT_RESULTS
    err = _err(capsys)
    assert "nothing stored in" in err and "None" not in err
    st = Store(tmp_path / "ci")
    st.put({"key": "a", "solver": "fem", "state": "planar", "level": 0})
    assert cli.main(["export", "--results", str(tmp_path), "--level", "3"]) == cli.EXIT_USAGE
    err = _err(capsys)
    assert err.endswith("error: --level 3 selected no stored row (names: <solver>-<state>; stored: "
                        "fem-planar (1))")


# -- 10. --out naming a file ------------------------------------------------------------------------
@pytest.mark.parametrize("cmd", ["report", "export", "run"])
def test_out_naming_a_file_is_refused_in_one_line(cmd, tmp_path, capsys):
    st = Store(tmp_path / "ci")
    st.put({"key": "a", "solver": "fem", "state": "planar", "level": 0})
    afile = tmp_path / "afile"
    afile.write_text("x")
    for out in (afile, afile / "sub"):
        assert cli.main([cmd, "--results", str(tmp_path), "--out", str(out)]) == cli.EXIT_RESULTS
        err = _err(capsys)
        assert "\n" not in err and "Traceback" not in err and "not a folder" in err and str(afile) in err
    assert afile.read_text() == "x"


# -- 11. atomic figures, temporary files of a killed writer -------------------------------------------
def test_a_full_disk_leaves_no_truncated_figure(tmp_path, monkeypatch):
    pytest.importorskip("matplotlib")
    from paper_figures._common import pyplot, save

    plt = pyplot()
    fig, ax = plt.subplots()
    ax.plot([0, 1], [0, 1])
    old = save(fig, tmp_path, "f.png").read_bytes()

    def full(fd):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(os, "fsync", full)
    fig, ax = plt.subplots()
    ax.plot([0, 1], [1, 0])
    with pytest.raises(OSError) as info:
        save(fig, tmp_path, "f.png")
    assert info.value.errno == errno.ENOSPC
    assert (tmp_path / "f.png").read_bytes() == old
    assert sorted(p.name for p in tmp_path.iterdir()) == ["f.png"]  # no temporary left either


def test_the_next_run_cleans_the_temporaries_a_kill_left(tmp_path):
    st = Store(tmp_path / "ci")
    st.put({"key": "a"}, {"p": np.zeros(3)})
    old = time.time() - 60
    stale = [st.root / ".observations.csv.x1y2.tmp", st.root / "profiles" / ".a.npz.q9.tmp",
             st.root / ".probe.abc"]
    keep = [st.root / "notes.tmp", st.root / "profiles" / "a.npz", st.root / ".live.csv.z.tmp"]
    for p in stale + keep[:1] + keep[2:]:
        p.write_bytes(b"partial")
        os.utime(p, (old, old))
    assert Store(tmp_path / "ci").clean_temporaries(before=old - 1) == []  # none older than that
    fd = os.open(keep[2], os.O_RDWR)
    fcntl.flock(fd, fcntl.LOCK_EX)  # a live writer's temporary
    try:
        Store(tmp_path / "ci").check_writable()
    finally:
        os.close(fd)
    assert not any(p.exists() for p in stale) and all(p.exists() for p in keep)


def test_report_cleans_its_own_temporaries(tmp_path):
    from repro.report import build_report

    st = _one_state_store(tmp_path, ("planar",))
    figs = tmp_path / "out" / "figures"
    figs.mkdir(parents=True)
    left = figs / ".fig_planar_profiles.png.abc.tmp"
    left.write_bytes(b"")
    os.utime(left, (time.time() - 60,) * 2)
    build_report(st, tmp_path / "out", "ci")
    assert not left.exists() and not list(figs.glob(".*.tmp"))
    assert all(p.stat().st_size > 0 for p in figs.iterdir())
