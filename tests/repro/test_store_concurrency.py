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
