"""Caching that matches the cost: an edit of the observables re-observes the stored solutions without
solving; an edit of a solver solves again (``repro.versions``, ``Store.solution``)."""

from __future__ import annotations

import pytest

from repro import execute, observe_job, versions
from repro.archive import pack_solution, unpack_solution
from repro.plan import Job
from repro.results import Store
from solvers import get_solver
from solvers.api import Resolution, Scene

JOBS = [Job(solver, Scene(state="planar", T=T), Resolution("ci", -2))
        for solver in ("fem", "dmesh") for T in (0.01, 0.02)]


class CountingSolvers:
    """``get_solver`` that counts the solves (and can forbid them)."""

    def __init__(self, forbid: bool = False) -> None:
        self.calls, self.forbid = 0, forbid

    def __call__(self, name: str):  # type: ignore[no-untyped-def]
        real, outer = get_solver(name), self

        class Counted:
            def solve(self, scene, resolution):  # type: ignore[no-untyped-def]
                outer.calls += 1
                if outer.forbid:
                    raise AssertionError(f"{name} re-solved {scene.state} although only observables changed")
                return real.solve(scene, resolution)

        return Counted()


def _run(store: Store, monkeypatch: pytest.MonkeyPatch, forbid: bool = False) -> CountingSolvers:
    counter = CountingSolvers(forbid)
    monkeypatch.setattr(observe_job, "get_solver", counter)
    execute.run_jobs(store, JOBS, quiet=True)
    return counter


def test_editing_an_observable_reobserves_without_solving(tmp_path, monkeypatch):
    store = Store(tmp_path / "ci")
    assert _run(store, monkeypatch).calls == len(JOBS)
    before = store.observations().set_index("solve_key")

    # "edit" the observables: a new version of their code, and a changed definition of one of them
    monkeypatch.setattr(versions, "observables_version", lambda: "edited")
    plain = observe_job.observe

    def edited(sol):  # type: ignore[no-untyped-def]
        obs, prof = plain(sol)
        obs["x_star_mid"] = 2.0 * obs["x_star_mid"]
        return obs, prof

    monkeypatch.setattr(observe_job, "observe", edited)
    assert _run(store, monkeypatch, forbid=True).calls == 0
    after = store.observations().set_index("solve_key")
    assert len(after) == len(JOBS) and set(after.index) == set(before.index)
    assert (after.code_version != before.loc[after.index].code_version).all()
    for key in after.index:  # the new definition is applied; what the solve produced is unchanged
        assert after.loc[key, "x_star_mid"] == pytest.approx(2.0 * before.loc[key, "x_star_mid"], rel=1e-12)
        assert after.loc[key, "peak_compression_mid"] == before.loc[key, "peak_compression_mid"]
        assert after.loc[key, "wall_time"] == before.loc[key, "wall_time"]
        assert after.loc[key, "U"] == before.loc[key, "U"]


def test_editing_a_solver_solves_again(tmp_path, monkeypatch):
    store = Store(tmp_path / "ci")
    _run(store, monkeypatch)
    real = versions.solver_version
    # one place: ``code_version`` (the rows' keys) is derived from ``solver_version`` (the solutions')
    monkeypatch.setattr(versions, "solver_version", lambda s=None: "edited" if s == "fem" else real(s))
    counter = _run(store, monkeypatch)
    assert counter.calls == sum(j.solver == "fem" for j in JOBS)  # dmesh's rows and solutions still hold


def test_a_damaged_solution_is_solved_again(tmp_path, monkeypatch):
    store = Store(tmp_path / "ci")
    _run(store, monkeypatch)
    for f in (tmp_path / "ci" / "solutions").glob("*.sol"):
        data = f.read_bytes()
        f.write_bytes(data[:-10] + bytes(10))  # same length, last bytes zeroed: fails its checksum
    monkeypatch.setattr(versions, "observables_version", lambda: "edited")
    assert _run(store, monkeypatch).calls == len(JOBS)


def test_packed_solution_samples_as_the_original():
    sol = get_solver("fem").solve(Scene(state="planar"), Resolution("ci", -2))
    back = unpack_solution(pack_solution(sol))
    import numpy as np

    x, y = np.linspace(-3.9, 3.9, 17), np.linspace(-0.5, 0.5, 17)
    assert np.array_equal(back.sample_stress(x, y), sol.sample_stress(x, y))
    assert back.meta == sol.meta and back.scene == sol.scene
    assert unpack_solution(b"not a solution") is None
