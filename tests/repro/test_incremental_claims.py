"""Verdicts as soon as they can be given (issue 20): ``run`` judges and stores each claim once everything
its verdict reads is in, so an interrupted run keeps the verdicts of the claims whose solves finished."""

from __future__ import annotations

import pandas as pd
import pytest

from repro import cli
from repro import observe_job
from repro import run as R
from repro.claims import CLAIMS, by_id
from repro.results import Store
from tests.repro.test_export import MeshFake, use_fake

EXPR = "fem and plane_"


def _interrupt_at(monkeypatch: pytest.MonkeyPatch, key: str) -> None:
    """Ctrl-C when the job whose observation key is ``key`` starts solving."""
    solve = observe_job.solve_and_observe

    def solve_or_interrupt(job, fields=None, packed=None):  # type: ignore[no-untyped-def]
        if job.key("pinned") == key:
            raise KeyboardInterrupt
        return solve(job, fields, packed)

    monkeypatch.setattr(observe_job, "solve_and_observe", solve_or_interrupt)


def _plan(expr: str) -> tuple[list, dict, list]:
    pairs = R.select(expr)
    claims = list(dict.fromkeys(c for c, _ in pairs))
    wanted = {c.id: [s for c2, s in pairs if c2 is c] for c in claims}
    return claims, wanted, R.planned_jobs(claims, wanted, "ci")


def _rows(df: pd.DataFrame) -> pd.DataFrame:
    return df.sort_values(["claim", "solver"]).reset_index(drop=True)


def test_an_interrupted_run_keeps_the_verdicts_of_the_finished_claims(tmp_path, monkeypatch):
    use_fake(monkeypatch, MeshFake())
    claims, wanted, jobs = _plan(EXPR)
    last = jobs[-1].key("pinned")
    version = {s: "pinned" for s in ("fem", "dmesh", "evolver")}
    finished = {c.id for c in claims if last not in R.ClaimReads(c, "ci", version).jobs}
    assert finished and finished != {c.id for c in claims}  # the test means something: some, not all

    full = R.run(EXPR, base=tmp_path / "full", quiet=True)
    solve = observe_job.solve_and_observe
    _interrupt_at(monkeypatch, last)
    with pytest.raises(KeyboardInterrupt):
        R.run(EXPR, base=tmp_path / "cut", quiet=True)
    kept = Store(tmp_path / "cut" / "ci").claims()
    assert set(kept.claim) == finished
    assert len(Store(tmp_path / "cut" / "ci").observations()) == len(jobs) - 1
    # the stored verdicts are those of the complete run, column for column
    want = _rows(Store(tmp_path / "full" / "ci").claims())
    pd.testing.assert_frame_equal(_rows(kept), want[want.claim.isin(finished)].reset_index(drop=True))

    # the rerun resumes: one solve, and the whole table as the uninterrupted run's, in the same order
    monkeypatch.setattr(observe_job, "solve_and_observe", solve)
    rerun = R.run(EXPR, base=tmp_path / "cut", quiet=True)
    pd.testing.assert_frame_equal(rerun, full)
    pd.testing.assert_frame_equal(Store(tmp_path / "cut" / "ci").claims(),
                                  Store(tmp_path / "full" / "ci").claims())


def test_the_cli_exits_130_with_the_finished_claims_stored(tmp_path, monkeypatch, capsys):
    use_fake(monkeypatch, MeshFake())
    _, _, jobs = _plan(EXPR)
    _interrupt_at(monkeypatch, jobs[-1].key("pinned"))
    argv = ["run", "-k", EXPR, "--results", str(tmp_path), "--quiet"]
    assert cli.main(argv) == cli.EXIT_INTERRUPTED
    assert "finished rows are kept" in capsys.readouterr().err
    kept = Store(tmp_path / "ci").claims()
    assert not kept.empty and set(kept.solver) == {"fem"}


def test_a_claim_reading_the_branch_study_or_a_late_twin_waits_for_it(tmp_path):
    """Nothing stored, nothing planned: the claim could be judged at once, but not before the branch
    study of its solver has run, nor (dmesh) before its late twins are planned."""
    from repro.versions import code_versions

    c = by_id("wrinkle_wavelength_eps")
    assert R.uses_branch_study(c, "ci") and R.late_twin(c, "dmesh")
    for solvers, late in ((["fem"], False), (["dmesh"], True)):
        judged: list[str] = []
        store = Store(tmp_path / "-".join(solvers) / "ci")
        judge = R._Judge([c], {c.id: solvers}, store, "ci", code_versions(), solvers,
                         lambda cl: judged.append(cl.id) or [])
        judge.expect([])
        assert not judged
        judge.study_done()
        assert judged == ([] if late else [c.id])
        if late:
            judge.expect([], late_planned=True)
            assert judged == [c.id]


def test_non_wrinkled_jobs_come_first():
    """The planar, threshold and tension-field claims' solves are all planned before any wrinkled one."""
    claims = [c for c in CLAIMS if c.id in ("plane_poisson_contraction", "tft_energy_below_plane",
                                            "wrinkle_wavelength_eps")]
    jobs = R.planned_jobs(claims, {c.id: ["fem"] for c in claims}, "ci")
    states = [j.scene.state for j in jobs]
    first = states.index("wrinkled")
    assert "wrinkled" not in states[:first] and set(states[first:]) == {"wrinkled"}
    assert {"planar", "tension_field"} <= set(states[:first])


def test_a_claim_whose_judging_fails_stops_the_run_only_after_the_solves(tmp_path, monkeypatch):
    """The error is raised where it always was (after every solve), and the other claims are stored."""
    use_fake(monkeypatch, MeshFake())
    claims, _, jobs = _plan(EXPR)
    broken = claims[0].id
    real = R.evaluate_claim

    def evaluate_or_fail(c, *a, **kw):  # type: ignore[no-untyped-def]
        if c.id == broken:
            raise RuntimeError("evaluation bug (fake)")
        return real(c, *a, **kw)

    monkeypatch.setattr(R, "evaluate_claim", evaluate_or_fail)
    with pytest.raises(RuntimeError, match="evaluation bug"):
        R.run(EXPR, base=tmp_path, quiet=True)
    store = Store(tmp_path / "ci")
    assert len(store.observations()) == len(jobs)
    assert set(store.claims().claim) == {c.id for c in claims} - {broken}
