"""Executors: the local path unchanged, Dask rows identical to local ones, and a worker killed mid-scene
loses nothing finished (its job is resubmitted; one that kills every worker is an error row).

The Dask tests need the optional extra ``distributed`` and are skipped without it.  Workers in other
processes do not see a test's monkeypatch, so the identity test runs its workers as threads
(``processes=False``) and the kill test installs the fake solver in every worker process, restarted ones
included, through a ``WorkerPlugin``.
"""

from __future__ import annotations

import os
import signal
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from repro import cli
from repro import execute, observe_job
from repro import run as R
from repro.claims import by_id
from repro.executors import DaskExecutor, ExecutorError, LocalExecutor, MissingExtra, make_executor
from repro.plan import Job
from repro.results import Store
from repro.versions import code_versions
from solvers.api import Resolution, Scene
from tests.repro.test_export import MeshFake, use_fake

try:
    import distributed
    from distributed.diagnostics.plugin import WorkerPlugin
except ImportError:  # the extra is not installed: the Dask tests skip
    distributed = None
    WorkerPlugin = object  # type: ignore[assignment,misc]

needs_dask = pytest.mark.skipif(distributed is None,
                                reason='the optional extra "distributed" is not installed '
                                       '(pip install -e ".[distributed]")')


def _table(store: Store) -> pd.DataFrame:
    return store.observations(latest=False).sort_values("key").reset_index(drop=True)


def _same_store(a: Store, b: Store) -> None:
    ta, tb = _table(a), _table(b)
    pd.testing.assert_frame_equal(ta, tb[list(ta.columns)])
    for key in ta.key:
        for get in (Store.profiles, Store.field):
            fa, fb = get(a, key), get(b, key)
            assert (fa.keys() == fb.keys()
                    and all(np.array_equal(fa[k], fb[k]) for k in fa)), (get.__name__, key)


# -- the local executor and the run_jobs contract ---------------------------------------------------
class _Spy:
    """An executor that records its batches and what the store held when each began."""

    def __init__(self, store: Store) -> None:
        self.store, self.batches = store, []

    def run_batch(self, batch, finish, start=None):  # type: ignore[no-untyped-def]
        self.batches.append(([j.scene.state for j in batch], len(self.store.observations())))
        LocalExecutor().run_batch(batch, finish, start)

    def close(self) -> None:
        pass


def test_one_batch_of_every_job_not_stored(tmp_path, monkeypatch):
    """A buckling job needs no planar twin (its solution carries its prestress): the executor gets one
    batch of every job not yet stored, in the planned order, and a rerun gives it nothing."""
    use_fake(monkeypatch, MeshFake())
    store = Store(tmp_path / "ci")
    jobs = [Job("fem", Scene(state=st), Resolution("ci", lv))
            for st in ("buckling", "planar") for lv in (-2, -1)]
    spy = _Spy(store)
    R.run_jobs(store, jobs, quiet=True, executor=spy)
    # the fake refuses buckling: error rows, stored like any other
    assert spy.batches == [(["buckling", "buckling", "planar", "planar"], 0)]
    assert sorted(store.observations().status) == ["error", "error", "ok", "ok"]
    R.run_jobs(store, jobs, quiet=True, executor=spy)
    assert spy.batches[1:] == [([], 4)]


@pytest.mark.slow
def test_local_executor_in_processes_matches_serial(tmp_path):
    """The process-pool path of the local executor (real cheap solves: the pool's spawned workers do not
    see a monkeypatch) stores the same rows as the serial one, wall times aside."""
    jobs = [Job("fem", Scene(T=T), Resolution("ci", -2)) for T in (0.005, 0.01)]
    serial, pooled = Store(tmp_path / "a" / "ci"), Store(tmp_path / "b" / "ci")
    R.run_jobs(serial, jobs, quiet=True)
    R.run_jobs(pooled, jobs, n_workers=2, quiet=True)
    drop = ["wall_time"]
    pd.testing.assert_frame_equal(_table(serial).drop(columns=drop), _table(pooled).drop(columns=drop)[
        [c for c in _table(serial).columns if c not in drop]])
    for key in _table(serial).key:
        fa, fb = serial.field(key), pooled.field(key)
        assert fa.keys() == fb.keys() and all(np.allclose(fa[k], fb[k], rtol=1e-12, atol=0) for k in fa)


def test_missing_distributed_is_one_line(monkeypatch, capsys):
    monkeypatch.setitem(sys.modules, "distributed", None)  # as if not installed
    with pytest.raises(MissingExtra, match=r'extra "distributed": pip install -e "\.\[distributed\]"'):
        make_executor("dask")
    assert cli.main(["run", "-k", "fem and plane_poisson", "--executor", "dask"]) == cli.EXIT_USAGE
    err = capsys.readouterr().err
    assert "\n" not in err.strip() and 'extra "distributed"' in err


def test_scheduler_needs_dask(capsys):
    assert cli.main(["run", "--scheduler", "tcp://localhost:8786"]) == cli.EXIT_USAGE
    assert "--scheduler ADDRESS needs --executor dask" in capsys.readouterr().err


@needs_dask
def test_cli_threads_the_dask_executor_into_run(tmp_path, monkeypatch):
    import repro.run

    seen = {}

    def fake_run(expr, tier, solvers, base, jobs, quiet, executor=None):  # type: ignore[no-untyped-def]
        seen.update(executor=executor, jobs=jobs)
        return pd.DataFrame(columns=["claim", "solver", "verdict", "value", "uncertainty", "wall_time"])

    monkeypatch.setattr(repro.run, "run", fake_run)
    argv = ["run", "-k", "fem and plane_poisson", "--results", str(tmp_path), "--executor", "dask",
            "--jobs", "3", "--scheduler", "tcp://127.0.0.1:1"]
    assert cli.main(argv) == 0
    ex = seen["executor"]
    assert isinstance(ex, DaskExecutor) and ex.scheduler == "tcp://127.0.0.1:1" and ex.n_workers == 3
    assert ex._client is None  # never connected: the fake run solved nothing, and close() is harmless


@needs_dask
def test_unreachable_scheduler_is_one_line(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(DaskExecutor, "client", property(lambda self: (_ for _ in ()).throw(
        ExecutorError(f"cannot connect to the Dask scheduler at {self.scheduler}: timed out"))))
    argv = ["run", "-k", "fem and plane_poisson", "--results", str(tmp_path), "--executor", "dask",
            "--scheduler", "tcp://127.0.0.1:1", "--quiet"]
    assert cli.main(argv) == cli.EXIT_EXECUTOR
    err = capsys.readouterr().err
    assert "\n" not in err.strip() and "cannot connect to the Dask scheduler at tcp://127.0.0.1:1" in err


@needs_dask
def test_worker_on_other_code_is_refused():
    class Done:
        def result(self):  # type: ignore[no-untyped-def]
            return {}, {}, {}, None, "other"

    ex = DaskExecutor()
    ex._versions = {}
    job = Job("fem", Scene(), Resolution("ci", -2))
    with pytest.raises(ExecutorError, match="worker runs fem code version other"):
        ex._outcome(job, Done(), distributed, lambda s: "mine", execute.job_error_row)


# -- Dask ---------------------------------------------------------------------------------------------
@needs_dask
def test_dask_rows_identical_to_local(tmp_path, monkeypatch):
    """A LocalCluster of 2 workers stores the same rows, profiles and fields as the local run."""
    use_fake(monkeypatch, MeshFake())
    jobs = R.jobs_for([by_id("plane_linear_in_load"), by_id("plane_poisson_contraction")], ["fem"], "ci")
    local, dask = Store(tmp_path / "local" / "ci"), Store(tmp_path / "dask" / "ci")
    R.run_jobs(local, jobs, quiet=True)
    with DaskExecutor(n_workers=2, processes=False) as ex:
        R.run_jobs(dask, jobs, quiet=True, executor=ex)
        assert len(ex.client.scheduler_info()["workers"]) == 2
    assert len(_table(local)) == len(jobs)
    _same_store(local, dask)


class SlowFake(MeshFake):
    """The mesh fake; the scene ``slow`` = (T, level) marks its start (``started-<pid>-…``) and waits for
    the file ``release`` (at most 120 s) before it is solved."""

    def __init__(self, slow: tuple[float, int], marker_dir: str) -> None:
        super().__init__(marker_dir=marker_dir)
        self.slow = slow

    def solve(self, scene, resolution):  # type: ignore[no-untyped-def]
        if (scene.T, resolution.level) == self.slow:
            Path(self.marker_dir, f"started-{os.getpid()}-{time.time_ns()}").touch()
            deadline = time.time() + 120
            while not Path(self.marker_dir, "release").exists() and time.time() < deadline:
                time.sleep(0.05)
        return super().solve(scene, resolution)


class FakeOnWorkers(WorkerPlugin):  # type: ignore[misc,valid-type]
    """Installs ``SlowFake`` as every worker's solver, on workers started later (restarts) too."""

    def __init__(self, slow: tuple[float, int], marker_dir: str) -> None:
        self.slow, self.marker_dir = slow, marker_dir

    def setup(self, worker) -> None:  # type: ignore[no-untyped-def]
        fake = SlowFake(self.slow, self.marker_dir)
        observe_job.get_solver = lambda name: fake


def _kill_when_started(markers: Path, store_root: Path, n_before: int, seen: dict) -> threading.Thread:
    """A thread that waits for the slow job's start and for ``n_before`` stored rows, records the store,
    SIGKILLs the worker process running the slow job, and then releases later attempts."""

    def watch() -> None:
        deadline = time.time() + 120
        while time.time() < deadline:
            started = sorted(markers.glob("started-*"))
            if started and len(Store(store_root).observations()) >= n_before:
                seen["before"] = _table(Store(store_root))
                pid = int(started[0].name.split("-")[1])
                seen["pid"] = pid
                os.kill(pid, signal.SIGKILL)
                time.sleep(0.5)
                (markers / "release").touch()
                return
            time.sleep(0.05)
        (markers / "release").touch()

    t = threading.Thread(target=watch, daemon=True)
    t.start()
    return t


def _kill_sweep(tmp_path: Path) -> tuple[list[Job], Path, Store, dict, DaskExecutor]:
    markers = tmp_path / "markers"
    markers.mkdir()
    slow = (0.005, 0)
    jobs = [Job("fem", Scene(T=T), Resolution("ci", lv)) for T in (0.005, 0.01, 0.02) for lv in (-2, -1, 0)]
    jobs.sort(key=lambda j: (j.scene.T, j.resolution.level) != slow)  # the slow one first: the rest meanwhile
    store = Store(tmp_path / "res" / "ci")
    ex = DaskExecutor(n_workers=2, processes=True)
    ex.client.register_plugin(FakeOnWorkers(slow, str(markers)))
    seen: dict = {}
    _kill_when_started(markers, store.root, len(jobs) - 1, seen)
    return jobs, markers, store, seen, ex


def _finished(markers: Path) -> list[str]:
    """One entry per finished solve: ``<scene key>-<resolution key>``."""
    return sorted(p.name.rsplit("-", 1)[0] for p in markers.iterdir()
                  if not p.name.startswith(("started-", "release")))


@needs_dask
@pytest.mark.slow
def test_killed_worker_loses_nothing_finished(tmp_path):
    """SIGKILL the worker of a slow scene once the other rows are stored: they stay as they were, the
    job is resubmitted and finishes, every scene is solved to completion exactly once, and a rerun
    solves nothing."""
    jobs, markers, store, seen, ex = _kill_sweep(tmp_path)
    version = code_versions({"fem"})
    with ex:
        R.run_jobs(store, jobs, quiet=True, version=version, executor=ex)
        assert "pid" in seen, "the slow job's worker was never killed"
        after = _table(store)
        assert len(after) == len(jobs) and set(after.status) == {"ok"}
        before = seen["before"]
        assert len(before) == len(jobs) - 1
        # (dtypes aside: a column all NaN in the smaller table reads back as float, not as text)
        def text(df: pd.DataFrame) -> pd.DataFrame:
            return df.astype(object).where(df.notna(), "").astype(str)  # CSV: an empty text is NA

        pd.testing.assert_frame_equal(text(after[after.key.isin(before.key)].reset_index(drop=True)),
                                      text(before))
        assert len(list(markers.glob("started-*"))) == 2  # killed once, resubmitted once
        done = _finished(markers)
        assert len(done) == len(set(done)) == len(jobs)  # nothing finished was solved again
        R.run_jobs(store, jobs, quiet=True, version=version, executor=ex)
    assert _finished(markers) == done


@needs_dask
@pytest.mark.slow
def test_job_that_kills_every_worker_is_an_error_row(tmp_path):
    """With no failures allowed, the killed job becomes an error row naming the cause; the others are ok."""
    import dask

    with dask.config.set({"distributed.scheduler.allowed-failures": 0}):
        jobs, markers, store, seen, ex = _kill_sweep(tmp_path)
        with ex:
            R.run_jobs(store, jobs, quiet=True, version=code_versions({"fem"}), executor=ex)
    rows = _table(store)
    assert len(rows) == len(jobs)
    bad = rows[rows.status == "error"]
    assert len(bad) == 1 and bad["T"].iloc[0] == 0.005 and bad["level"].iloc[0] == 0
    assert "KilledWorker: 1 Dask workers died running this scene" in bad.message.iloc[0]
    assert (rows.status == "ok").sum() == len(jobs) - 1


def test_pool_workers_get_one_blas_thread_unless_the_user_chose(monkeypatch):
    import subprocess

    from repro.executors import THREAD_VARIABLES, single_threaded_children

    def child_sees() -> list[str]:
        code = "import os; print(' '.join(os.environ.get(k, '-') for k in %r))" % (THREAD_VARIABLES,)
        return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                              check=True).stdout.split()

    for k in THREAD_VARIABLES:
        monkeypatch.delenv(k, raising=False)
    monkeypatch.setenv("MKL_NUM_THREADS", "3")  # the user's choice is kept
    with single_threaded_children():
        assert child_sees() == ["1", "1", "1", "3"]
    assert child_sees() == ["-", "-", "-", "3"]  # restored


def test_a_serial_batch_releases_a_solvers_caches_after_each_run_of_its_state(monkeypatch):
    """issue 22: the serial executor drops a solver's reuse caches (``release_caches``) after the last job
    of a run of one solver and state, not between jobs of one run (where the cache is reused)."""
    from repro import executors
    from solvers import StateDispatchSolver

    released: list[str] = []
    monkeypatch.setattr(StateDispatchSolver, "release_caches", lambda self: released.append(self.name))
    monkeypatch.setattr(observe_job, "solve_and_observe",
                        lambda job, fields, packed: ({"wall_time": 0.0, "status": "ok"}, {}))
    wr = [Scene(state="wrinkled", eps=e) for e in (1e-7, 2e-7)]
    ci = Resolution("ci", -2)
    batch = [Job("fem", wr[0], ci), Job("fem", wr[1], ci), Job("dmesh", wr[0], ci),
             Job("fem", Scene(state="planar"), ci)]
    seen: list[list[str]] = []
    LocalExecutor().run_batch(batch, lambda job, *rest: seen.append(list(released)))
    assert seen == [[], ["fem"], ["fem", "dmesh"], ["fem", "dmesh", "fem"]]
    assert [executors.last_of_kind(batch, i) for i in range(4)] == [False, True, True, True]


def test_fem_release_caches_empties_the_hessian_structure_cache():
    from solvers import get_solver
    from solvers.fem.fvk_assembly import ElementAssembler

    ElementAssembler._cache[("test",)] = object()  # type: ignore[assignment]
    get_solver("fem").release_caches()
    assert ElementAssembler._cache == {}
    get_solver("dmesh").release_caches()  # a solver without caches: a no-op
