"""The audit of the committed standard-tier store (issue 20): checksums and provenance of every archived
table, and a re-solve of an archived row compared with it (U to 1e-9 relative, λ and A to 1e-6).

The committed archive is audited as it is (it may hold few or no rows); the failure paths run on a tiny
archive built here by real cheap solves (planar, standard tier, level −4: 339 triangles, < 1 s each)."""

from __future__ import annotations

import dataclasses

import hashlib
import json
from pathlib import Path

import pandas as pd
import pytest

from repro import archive_audit as A
from repro import cli
from repro import execute, observe_job, versions
from repro.plan import Job
from repro.results import Store
from solvers import SOLVER_NAMES
from solvers.api import Resolution, Scene

ROOT = Path(__file__).resolve().parents[2]
COMMITTED = ROOT / "results" / "standard"


def test_the_committed_archive_passes_its_audit():
    """What CI checks: every archived table matches the manifest, and the cheapest wrinkled row per
    solver re-solves to its stored values where its code version is current (stale ones are reported)."""
    rep = A.audit(COMMITTED)
    assert rep.ok, "\n".join(rep.lines())
    assert (COMMITTED / A.MANIFEST).is_file()  # committed, even while the archive is empty
    if not rep.tables:
        assert any(line.startswith("archive empty: all ") for line in rep.lines())


def _tiny_archive(tmp_path: Path) -> Path:
    folder = tmp_path / "results" / "standard"
    store = Store(folder)
    jobs = [Job(s, Scene(state="planar"), Resolution("standard", -4)) for s in ("fem", "dmesh")]
    execute.run_jobs(store, jobs, quiet=True)
    A.write_manifest(folder)
    return folder


def _perturb_energy(monkeypatch: pytest.MonkeyPatch, factor: float) -> None:
    """A solver change: every solution's energy multiplied by ``factor`` (code version unchanged)."""
    real = observe_job.get_solver

    class Changed:
        def __init__(self, name: str) -> None:
            self.inner = real(name)

        def solve(self, scene, resolution):  # type: ignore[no-untyped-def]
            sol = self.inner.solve(scene, resolution)
            return dataclasses.replace(sol, energy=sol.energy * factor)

    monkeypatch.setattr(observe_job, "get_solver", Changed)


@pytest.fixture
def tiny(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """The tiny archive, with the code versions of the test's start held for its duration (another
    edit of a solver's package while it runs must not make its rows stale)."""
    held = {s: versions.code_version(s) for s in SOLVER_NAMES}
    monkeypatch.setattr(versions, "code_version", lambda solver=None: held[solver])
    return _tiny_archive(tmp_path)


def test_a_current_row_reproduces(tiny):
    rep = A.audit(tiny, states=("planar",))
    assert rep.ok, "\n".join(rep.lines())
    assert sorted(r.solver for r in rep.resolved) == ["dmesh", "fem"]
    assert all(r.status == "reproduced" for r in rep.resolved)
    manifest = json.loads((tiny / A.MANIFEST).read_text())
    obs = manifest["tables"]["observations.csv"]
    assert obs["rows"] == 2 and set(obs["code_versions"]) == {"fem", "dmesh"}
    assert obs["sha256"] == hashlib.sha256((tiny / "observations.csv").read_bytes()).hexdigest()
    assert len(rep.pending) == len(A.expected_claim_rows())  # no claim archived: all pending, not failed


def _edit_U(folder: Path, fix_trailer: bool) -> None:
    """Change the first row's U in its last digits (and, if ``fix_trailer``, recompute the table's own
    checksum line, as an edit that knows the format would)."""
    path = folder / "observations.csv"
    head, _, _ = path.read_bytes().rpartition(b"# sha256=")
    store = Store(folder)
    u = repr(float(store.observations().U.iloc[0]))
    assert u.encode() in head
    edited = head.replace(u.encode(), repr(float(u) * (1 + 1e-6)).encode(), 1)
    digest = hashlib.sha256(edited if fix_trailer else head).hexdigest()
    path.write_bytes(edited + b"# sha256=" + digest.encode() + b"\n")


@pytest.mark.parametrize("fix_trailer", [False, True])
def test_an_edited_archived_number_fails_the_audit(tiny, fix_trailer, capsys):
    assert A.audit(tiny, resolve=False).ok
    _edit_U(tiny, fix_trailer)
    rep = A.audit(tiny, resolve=False)
    assert not rep.ok
    expected = "does not match its SHA-256 in ARCHIVE.json" if fix_trailer else "does not match its checksum"
    assert any(expected in f for f in rep.failures), rep.failures
    assert cli.main(["audit", "--results", str(tiny.parent), "--no-resolve"]) == cli.EXIT_RESULTS
    assert "FAILED" in capsys.readouterr().out


def test_a_solver_change_that_no_longer_reproduces_a_current_row_fails(tiny, monkeypatch, capsys):
    _perturb_energy(monkeypatch, 1 + 1e-11)  # below the tolerance: still reproduced
    assert A.audit(tiny, states=("planar",)).ok
    _perturb_energy(monkeypatch, 1 + 1e-8)  # ten times the tolerance
    rep = A.audit(tiny, states=("planar",))
    assert not rep.ok and all(r.status == "irreproducible" for r in rep.resolved)
    assert all("U = " in r.detail and "> 1e-09" in r.detail for r in rep.resolved)
    monkeypatch.setattr(A, "audit", lambda folder, resolve=True, quiet=True: rep)
    assert cli.main(["audit", "--results", str(tiny.parent)]) == cli.EXIT_RESULTS
    assert "irreproducible" in capsys.readouterr().out


def test_a_row_of_another_code_version_is_stale_not_failed(tiny, monkeypatch):
    _perturb_energy(monkeypatch, 2.0)  # would fail, were it solved
    monkeypatch.setattr(versions, "code_version", lambda solver=None: "0123456789")
    rep = A.audit(tiny, states=("planar",))
    assert rep.ok and [r.status for r in rep.resolved] == ["stale", "stale"]
    assert rep.stale and all("not the current 0123456789" in s for s in rep.stale)


def test_a_table_written_after_sealing_or_a_missing_manifest_fails(tiny):
    Store(tiny).upsert("extremes", __import__("pandas").DataFrame(
        [{"extreme": "x", "solver": "fem", "outcome": "ok"}]), ("extreme", "solver"))
    rep = A.audit(tiny, resolve=False)
    assert not rep.ok and any("is not in ARCHIVE.json" in f for f in rep.failures)
    A.write_manifest(tiny)
    assert A.audit(tiny, resolve=False).ok
    (tiny / A.MANIFEST).unlink()
    assert any("no ARCHIVE.json" in f for f in A.audit(tiny, resolve=False).failures)


def test_an_absent_archive_is_all_pending(tmp_path, capsys):
    rep = A.audit(tmp_path / "nothing" / "standard")
    assert rep.ok and not rep.tables and len(rep.pending) == len(A.expected_claim_rows())
    assert cli.main(["audit", "--results", str(tmp_path / "nothing")]) == 0
    out = capsys.readouterr().out
    assert f"archive empty: all {len(A.expected_claim_rows())} claim rows pending" in out


# -- the report's section -----------------------------------------------------------------------------
def test_an_empty_archive_renders_as_all_pending(tmp_path):
    from repro.report_archive import archive_section

    n = len({c for c, _ in A.expected_claim_rows()})
    folders = [tmp_path / "absent" / "standard"] + ([] if A.audit(COMMITTED, False).tables else [COMMITTED])
    for folder in folders:
        text = archive_section(folder, pd.DataFrame(), {})
        assert f"archive empty: all {n} claims pending; computed by `{A.COMMAND}`" in text


def test_an_archive_of_observations_only_says_so(tiny):
    """A partial run's rows are archived before any claim can be judged: the section counts them."""
    from repro.report_archive import archive_section

    n = len({c for c, _ in A.expected_claim_rows()})
    text = archive_section(tiny, pd.DataFrame(), {})
    said = f"no claim judged yet (2 observation rows archived: `ARCHIVE.json`): all {n} claims pending"
    assert said in text
    assert "archive empty" not in text


def test_archived_verdicts_are_labelled_current_stale_or_pending(tmp_path):
    from repro.report_archive import archive_section
    from repro.report_html import render

    folder = tmp_path / "results" / "standard"
    rows = [{"claim": "plane_poisson_contraction", "solver": "fem", "verdict": "pass", "value": 0.004,
             "uncertainty": 1e-6, "code_version": "aaaaaaaaaa"},
            {"claim": "plane_poisson_contraction", "solver": "dmesh", "verdict": "fail", "value": 0.0041,
             "uncertainty": 1e-6, "code_version": "bbbbbbbbbb"}]
    Store(folder).write_claims(pd.DataFrame(rows))
    A.write_manifest(folder)
    date = json.loads((folder / A.MANIFEST).read_text())["tables"]["claims.csv"]["code_versions"]["fem"][
        "aaaaaaaaaa"]["archived"]
    ci = pd.DataFrame([{"claim": "plane_poisson_contraction", "solver": "fem", "verdict": "inconclusive"}])
    text = archive_section(folder, ci, {"fem": "aaaaaaaaaa", "dmesh": "cccccccccc"})
    fem = next(line for line in text.splitlines() if "| plane_poisson_contraction | fem |" in line)
    dm = next(line for line in text.splitlines() if "| plane_poisson_contraction | dmesh |" in line)
    assert "| inconclusive | pass | 0.004 ± 1e-06 |" in fem and f"code aaaaaaaaaa, {date}" in fem
    assert fem.endswith("| current |")
    assert "| not run | fail |" in dm and "STALE: the current code is cccccccccc" in dm
    assert "1 stale" in text
    pending = len(A.expected_claim_rows()) - 2
    assert f"Pending (not archived yet; `{A.COMMAND}` computes them): {pending} claim rows" in text
    assert "`plane_linear_in_load` (fem, dmesh, evolver)" in text
    page = render(tier="ci", title="t", intro_md="", prov={}, warnings=[], claims=pd.DataFrame(), figs=[],
                  failed_figs=[], fits={}, studies_md="", tail_md="", archive_md=text)
    assert "Standard tier: the archived verdicts" in page and "STALE: the current code is cccccccccc" in page


def test_the_report_carries_the_section(tmp_path):
    """``build_report`` of a ci store beside which no standard archive lies: the section says so."""
    pytest.importorskip("matplotlib")
    from repro.report import build_report
    from repro.report_archive import SECTION_TITLE

    store = Store(tmp_path / "results" / "ci")
    from repro.evaluate import ClaimResult

    row = ClaimResult("plane_poisson_contraction", "fem", "pass", "", tier="ci", value=0.004)
    store.write_claims(pd.DataFrame([row.record()]))
    md, page = build_report(store, tmp_path / "out", "ci")
    n = len({c for c, _ in A.expected_claim_rows()})
    text = md.read_text()
    assert f"## {SECTION_TITLE}" in text and f"archive empty: all {n} claims pending" in text
    assert SECTION_TITLE in page.read_text()


def test_a_command_that_writes_into_the_standard_store_seals_it(tmp_path, monkeypatch):
    """``bench --tier standard`` (as extremes, branches, all; run seals itself) leaves a store whose
    manifest covers the table it wrote: the audit passes, the store can be committed as it is."""
    import repro.workprecision as W

    wp = pd.DataFrame([{"solver": "fem", "state": "planar", "observable": "U", "level": 0, "error": 1e-3}])
    monkeypatch.setattr(W, "series", lambda solvers, expr=None: ["fem-planar"])
    monkeypatch.setattr(W, "work_precision", lambda store, tier, solvers, quiet=False, only=None: wp)
    assert cli.main(["bench", "--tier", "standard", "--results", str(tmp_path), "--quiet"]) == 0
    manifest = json.loads((tmp_path / "standard" / A.MANIFEST).read_text())
    assert manifest["tables"]["work_precision.csv"]["rows"] == 1
    assert A.audit(tmp_path / "standard", resolve=False).ok


def test_the_cheapest_row_of_the_current_code_is_the_one_solved_again(tiny):
    store = Store(tiny)
    fem = next(r for r in store.observations().to_dict("records") if r["solver"] == "fem")
    old = dict(fem, key=fem["key"].replace(fem["code_version"], "0ldversion"), code_version="0ldversion",
               wall_time=0.0)
    store.put(old)
    assert A.cheapest_rows(tiny, "planar")["fem"]["code_version"] == "0ldversion"  # cheapest of all
    current = {"fem": fem["code_version"]}
    assert A.cheapest_rows(tiny, "planar", current)["fem"]["key"] == fem["key"]
    A.write_manifest(tiny)
    rep = A.audit(tiny, states=("planar",))
    assert rep.ok and [r.status for r in rep.resolved] == ["reproduced", "reproduced"]
    assert "MB committed" in rep.lines()[0]


def test_the_progress_table_shows_each_wrinkled_solve_in_stale_or_missing(tmp_path):
    """A partial archive says, per solver × scene and level, what it holds: the status and rows per
    wavelength of a current row, "stale: …" for another code version's, "—" for none."""
    from repro.plan import jobs_for
    from repro.report_archive import archive_progress, archive_section
    from repro.run import select

    folder = tmp_path / "results" / "standard"
    claims = list(dict.fromkeys(c for c, _ in select(None) if "wrinkled" in c.needs))
    fem = [j for j in jobs_for(claims, ["fem"], "standard") if j.scene.state == "wrinkled"]
    store = Store(folder)
    for job, version, status in ((fem[0], "aaaaaaaaaa", "ok"), (fem[1], "zzzzzzzzzz", "under-resolved")):
        store.put({"key": job.key(version), "solver": "fem", "state": "wrinkled", "tier": "standard",
                   "level": job.resolution.level, "L": job.scene.L, "T": job.scene.T, "eps": job.scene.eps,
                   "status": status, "rows_per_wavelength": 12.5, "rows_needed": 10.8,
                   "code_version": version})
    table = archive_progress(folder, {"fem": "aaaaaaaaaa", "dmesh": "bbbbbbbbbb"})
    cells = table.drop(columns=["solver", "L̃", "T̃", "ε"]).to_numpy().ravel().tolist()
    assert len(cells) == 2 * len(fem)  # both solvers' wrinkled solves of every level
    assert cells.count("ok (12.5 of 10.8 rows)") == 1
    assert cells.count("stale: under-resolved (12.5 of 10.8 rows)") == 1
    assert cells.count("—") == len(cells) - 2
    text = archive_section(folder, pd.DataFrame(), {"fem": "aaaaaaaaaa", "dmesh": "bbbbbbbbbb"})
    assert f"fem 1 of {len(fem)} by the current code (1 more by an older one, stale)" in text
    assert f"dmesh 0 of {len(fem)} by the current code." in text


def test_the_row_solved_again_is_the_least_work_from_scratch_not_the_least_stored_time(tiny):
    """A row whose stored wall time is small because an earlier solve's chain minima were kept is not the
    cheapest to solve again: the coarsest level first, then the largest ε, then the mesh, then the wall
    time — a half-size sheet at a smaller ε (the L̃ sweep's, with a longer chain) is not picked."""
    store = Store(tiny)
    fem = next(r for r in store.observations().to_dict("records") if r["solver"] == "fem")
    first = dict(fem, key=fem["key"] + "a", eps=2e-9, wall_time=10.0)  # solved its chain
    kept_chain = dict(fem, key=fem["key"] + "b", eps=1e-9, wall_time=1.0)  # the chain's points kept
    finer = dict(fem, key=fem["key"] + "c", eps=4e-9, level=fem["level"] + 1,
                 n_triangles=fem["n_triangles"] * 4, wall_time=0.5)
    shorter = dict(fem, key=fem["key"] + "d", eps=1e-9, L=fem["L"] / 2,
                   n_triangles=fem["n_triangles"] // 2, wall_time=0.5)
    for r in (first, kept_chain, finer, shorter):
        store.put(r)
    store.put(dict(fem, eps=1e-9, wall_time=20.0))  # the tiny archive's own row: smaller ε, slower
    assert A.cheapest_rows(tiny, "planar", {"fem": fem["code_version"]})["fem"]["key"] == first["key"]
