"""A solver that cannot run here (an external binary missing, or not opted in) is skipped with its reason."""

from repro import evaluate, plan
from repro import verdict as V
from repro.claims import by_id
from repro.results import Store
from tests.repro.fakes import FakeSolver


def test_unavailable_solver_is_skipped_not_solved(tmp_path, monkeypatch):
    fake = FakeSolver()
    fake.unavailable, fake.states = "binary not on PATH", ()
    for mod in (plan, evaluate):
        monkeypatch.setattr(mod, "get_solver", lambda name: fake)
    c = by_id("plane_poisson_contraction")
    assert plan.jobs_for([c], ["fem"], "ci") == []
    r = evaluate.evaluate(c, "fem", Store(tmp_path / "ci"), "ci", version="pinned")
    assert r.verdict == V.SKIPPED and "binary not on PATH" in r.reason and fake.calls == 0
