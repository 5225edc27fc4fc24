"""Concurrent writers into one results folder lose no row (issue 12: two `repro run` processes lost rows).

The writers are separate processes (``multiprocessing`` spawn: fresh interpreters, as the runner's
workers and two terminals are), started together behind a barrier so that their writes interleave.
"""

from __future__ import annotations

import multiprocessing as mp
import time
from pathlib import Path

import numpy as np
import pandas as pd

from repro.results import Store


def _runner_like(root: str, keys: list[str], delay: float, start: mp.synchronize.Event) -> int:  # type: ignore[name-defined]
    """What ``run_jobs`` does per job: skip a row already stored (by anyone), else "solve" and put it."""
    store = Store(root)
    start.wait()
    solved = 0
    for k in keys:
        if store.get(k) is not None:
            continue
        time.sleep(delay)
        store.put({"key": k, "solver": "fem", "state": "planar", "level": int(k.split("-")[1]), "value": 1.0},
                  {"s": np.arange(3.0)})
        solved += 1
    return solved


def _many_puts(root: str, writer: int, n: int, start: mp.synchronize.Event) -> None:  # type: ignore[name-defined]
    store = Store(root)
    start.wait()
    for i in range(n):
        store.put({"key": f"w{writer}-{i}", "writer": writer, "i": i, "level": i})


def _many_upserts(root: str, writer: int, n: int, start: mp.synchronize.Event) -> None:  # type: ignore[name-defined]
    store = Store(root)
    start.wait()
    for i in range(n):
        # one row of its own per call, and one shared row that every writer overwrites
        store.write_claims(pd.DataFrame([{"claim": f"c{i}", "solver": f"s{writer}", "verdict": "PASS"},
                                         {"claim": "shared", "solver": "fem", "verdict": f"by {writer}"}]))


def _child(target, args: tuple, start, ready, out) -> None:  # type: ignore[no-untyped-def]
    ready.put(1)
    out.put(target(*args, start))


def _run_all(target, arglists: list[tuple]) -> list:  # type: ignore[no-untyped-def]
    """Run ``target(*args, start)`` for each args in its own spawned process; return their results."""
    ctx = mp.get_context("spawn")
    start, ready, out = ctx.Event(), ctx.Queue(), ctx.Queue()
    procs = [ctx.Process(target=_child, args=(target, args, start, ready, out)) for args in arglists]
    for p in procs:
        p.start()
    for _ in procs:  # every interpreter has started: release them together
        ready.get(timeout=120)
    start.set()
    results = [out.get(timeout=120) for _ in procs]
    for p in procs:
        p.join(30)
        assert p.exitcode == 0
    return results


def test_two_processes_on_overlapping_selections(tmp_path: Path) -> None:
    """The defect of issue 12: A runs keys 0–29, B (overlapping) 15–44; every row of both must survive."""
    root = str(tmp_path / "ci")
    a = [f"k-{i}" for i in range(30)]
    b = [f"k-{i}" for i in range(15, 45)]
    solved = _run_all(_runner_like, [(root, a, 0.02), (root, b, 0.02)])
    store = Store(root)
    obs = store.observations(latest=False)
    assert sorted(obs.key) == sorted(set(a) | set(b))
    assert 45 <= sum(solved) <= 60  # overlap solved at most twice, nothing solved three times
    assert store.verify() == ["observations"]
    assert all(store.profiles(k)["s"].tolist() == [0.0, 1.0, 2.0] for k in obs.key)


def test_many_small_writers(tmp_path: Path) -> None:
    """8 processes × 20 puts, as fast as they can: all 160 rows present, the table verifies."""
    root = str(tmp_path / "ci")
    _run_all(_many_puts, [(root, w, 20) for w in range(8)])
    store = Store(root)
    obs = store.observations(latest=False)
    assert len(obs) == 160 and set(obs.key) == {f"w{w}-{i}" for w in range(8) for i in range(20)}
    assert (obs.tier == "ci").all()
    assert sorted(p.name for p in Path(root).iterdir()) == [".lock", "observations.csv"]  # no temporaries


def test_many_upserting_writers(tmp_path: Path) -> None:
    """4 processes × 10 claim upserts: each writer's rows all kept, the shared row exactly once."""
    root = str(tmp_path / "ci")
    _run_all(_many_upserts, [(root, w, 10) for w in range(4)])
    claims = Store(root).claims()
    own = claims[claims.claim != "shared"]
    assert len(own) == 40
    assert set(zip(own.claim, own.solver)) == {(f"c{i}", f"s{w}") for w in range(4) for i in range(10)}
    shared = claims[claims.claim == "shared"]
    assert len(shared) == 1 and shared.verdict.iloc[0] in {f"by {w}" for w in range(4)}


# -- per-job claims: two runs on one folder share the jobs (repro.job_claims) ------------------------

def _install_fake(fake) -> None:  # type: ignore[no-untyped-def]
    """The fake solver everywhere the harness looks one up, and a pinned code version (in this process)."""
    from repro import evaluate, observe_job, plan, run, versions

    for mod in (run, plan, observe_job, evaluate):
        mod.get_solver = lambda name: fake  # type: ignore[attr-defined]
    versions.code_version = lambda solver=None: "pinned"


def _plane_jobs() -> list:  # type: ignore[type-arg]
    from repro import run as R
    from repro.claims import by_id

    return R.jobs_for([by_id("plane_linear_in_load")], ["fem"], "ci")


def _run_jobs_child(root: str, markers: str, start: mp.synchronize.Event) -> int:  # type: ignore[name-defined]
    """A whole ``run_jobs`` of the nine planar jobs with a slow fake solver; returns how many it solved."""
    from repro import run as R
    from tests.repro.fakes import FakeSolver

    fake = FakeSolver(delay=0.3, marker_dir=markers)
    _install_fake(fake)
    store = Store(root)
    jobs = _plane_jobs()
    start.wait()
    R.run_jobs(store, jobs, quiet=True)
    return fake.calls


def test_two_runs_share_the_jobs(tmp_path: Path) -> None:
    """Two ``run_jobs`` of the same nine jobs, started together: every job solved exactly once (each run
    claims a job right before solving it and reads the store again), both runs did part of the work, and
    each ends with all nine rows; no claim file is left."""
    root, markers = tmp_path / "ci", tmp_path / "markers"
    markers.mkdir()
    solved = _run_all(_run_jobs_child, [(str(root), str(markers)), (str(root), str(markers))])
    names = [p.name.rsplit("-", 1)[0] for p in markers.iterdir()]  # "<scene>-<resolution>" per solve
    assert len(names) == len(set(names)) == 9 and sum(solved) == 9
    assert min(solved) >= 1
    assert len(Store(root).observations()) == 9
    assert list((root / ".claims").iterdir()) == []


def test_a_held_job_is_waited_for_then_solved_if_its_holder_stored_none(tmp_path: Path, monkeypatch) -> None:
    """A job another run holds is put off, waited for after the rest, and solved here when its holder lets
    go without storing a row (a run that died: the kernel drops its lock)."""
    import threading

    from repro import run as R
    from repro.job_claims import JobClaims
    from tests.repro.fakes import FakeSolver

    fake = FakeSolver()
    for mod in ("run", "plan", "observe_job", "evaluate"):
        monkeypatch.setattr(f"repro.{mod}.get_solver", lambda name: fake)
    monkeypatch.setattr("repro.versions.code_version", lambda solver=None: "pinned")
    store, jobs = Store(tmp_path / "ci"), _plane_jobs()
    other = JobClaims(store.root)
    held_key = jobs[3].key("pinned")
    assert other.claim(held_key)
    assert not JobClaims(store.root).claim(held_key)  # another claim (flock per open file) is refused
    done = threading.Event()
    worker = threading.Thread(target=lambda: (R.run_jobs(store, jobs, quiet=True), done.set()))
    worker.start()
    deadline = time.time() + 60
    while fake.calls < 8 and time.time() < deadline:
        time.sleep(0.01)
    time.sleep(0.2)
    assert fake.calls == 8 and not done.is_set() and store.get(held_key) is None  # waiting for the holder
    other.release(held_key)
    worker.join(60)
    assert done.is_set() and fake.calls == 9 and len(store.observations()) == 9
