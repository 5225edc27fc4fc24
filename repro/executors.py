"""Executors: where the solves of a batch of jobs run — here (serially or in a process pool) or on Dask.

``repro.execute.run_jobs`` skips the rows already stored (and re-observes the stored solutions) and
stores each finished row; an executor only solves.  Its one method, ``run_batch(batch, finish)``,
solves every job of ``batch`` and calls ``finish(job, row, profiles, fields, packed)`` in the
submitting process as each one completes, so a row is in the store as soon as its solve has finished,
whatever becomes of the others.  Workers return ``(row, profiles, fields, packed solution)`` and never
write the store: the store's lock and atomic merge stay in one process per sweep, and a worker on
another machine needs no access to the results folder.

- ``LocalExecutor(n_workers)``: serial for one worker (a heavy job in a child process of its own,
  ``repro.job_process``), else a ``ProcessPoolExecutor`` of spawned processes that ignore Ctrl-C and
  exit with their parent (no extra install).
- ``DaskExecutor(scheduler=None, n_workers=2)``: a ``distributed`` client, on a ``LocalCluster`` by
  default or on the scheduler at ``scheduler`` (e.g. one started by dask-jobqueue on SLURM).  Needs the
  optional extra ``distributed`` (``pip install -e ".[distributed]"``).  A worker that dies mid-scene
  loses nothing already finished: Dask resubmits its job to another worker; a job that has killed
  ``distributed.scheduler.allowed-failures`` + 1 workers (default 4) is recorded as an error row
  naming the cause, and the sweep goes on.  A worker that runs other code than the submitting process
  (another checkout: ``code_version`` differs) is refused with ``ExecutorError``, before its row could
  be stored under the submitter's version.

NOTE: Dask's nanny starts its workers with ``OMP_NUM_THREADS=MKL_NUM_THREADS=OPENBLAS_NUM_THREADS=1``
(``distributed.nanny.pre-spawn-environ``), as a sweep of many solves wants.  A row is then identical,
bit for bit, to the local run's under the same setting; against a local run with multithreaded BLAS an
energy may differ in its last bit (summation order), which no verdict can see.
"""

from __future__ import annotations

import concurrent.futures
import contextlib
import ctypes
import json
import logging
import math
import multiprocessing as mp
import os
import signal
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path
from typing import TYPE_CHECKING, Any, Callable, Iterator, Protocol

from repro import observe_job
from repro.job_process import children_ignore_sigint as _children_ignore_sigint
# THREAD_VARIABLES: thread counts of the BLAS/OpenMP libraries, set to 1 for pool workers (as Dask's nanny
# does); declared in job_process, whose children get this process's own
from repro.job_process import (THREAD_VARIABLES, exit_with_parent, heavy, single_threaded_children,
                               solve_in_child)
from repro.observe_job import job_error_row
from repro.versions import code_version
from solvers import get_solver

if TYPE_CHECKING:
    from repro.plan import Job

__all__ = ["EXECUTORS", "ExecutorError", "MissingExtra", "Executor", "LocalExecutor", "DaskExecutor",
           "make_executor", "scheduler_kwargs", "release_freed_memory", "THREAD_VARIABLES",
           "single_threaded_children"]

#: Names accepted by ``--executor``.
EXECUTORS = ("local", "dask")

#: ``finish(job, row, profiles, fields, packed)``: store one finished job (in the submitting process).
Finish = Callable[["Job", dict, dict, dict, "bytes | None"], None]
#: ``start(job)``: called right before ``job`` is solved; False skips it (``repro.job_claims``: another run
#: holds it, or stored it since the plan).  A pool or Dask starts every job of a batch at once.
Start = Callable[["Job"], bool]


class ExecutorError(RuntimeError):
    """An executor that cannot run (extra not installed, scheduler unreachable, workers on other code)."""


class MissingExtra(ExecutorError):
    """The optional extra an executor needs is not installed (the message names it)."""


class Executor(Protocol):
    """Solves batches of jobs; ``finish`` is called in the submitting process as each one completes."""

    def run_batch(self, batch: list[Job], finish: Finish, start: Start | None = None) -> None: ...

    def close(self) -> None: ...


def solve_job(job: Job, release_caches: bool = False) -> tuple[dict, dict, dict, bytes | None]:
    """Solve one job where it runs (a worker): ``(row, profiles, fields, packed solution or None)``, as
    ``solve_and_observe``; ``release_caches``: then drop the solver's reuse caches
    (``StateDispatchSolver.release_caches``: the job is the last of its solver and state in the batch)."""
    fields: dict = {}
    packed: list[bytes] = []
    # through the module, so that a test's monkeypatch of it is seen
    row, prof = observe_job.solve_and_observe(job, fields, packed)
    if release_caches:
        get_solver(job.solver).release_caches()
    if float(row.get("wall_time") or 0.0) >= 1.0 or release_caches:
        release_freed_memory()
    return row, prof, fields, (packed[0] if packed else None)


def last_of_kind(batch: list[Job], i: int) -> bool:
    """Whether ``batch[i]`` is the last job of a run of one solver and state (the next one differs, or
    there is none): where a serial executor releases the solver's caches (issue 22)."""
    nxt = batch[i + 1] if i + 1 < len(batch) else None
    return nxt is None or (nxt.solver, nxt.scene.state) != (batch[i].solver, batch[i].scene.state)


def _started(batch: list[Job], start: Start | None) -> list[Job]:
    """The jobs of ``batch`` that ``start`` lets begin (all of them at once: a pool's or Dask's batch)."""
    return batch if start is None else [j for j in batch if start(j)]


def release_freed_memory() -> None:
    """Hand the C heap's freed pages back to the system (glibc ``malloc_trim(0)``; a no-op elsewhere).

    NOTE: measured (issue 22): after a fem wrinkled solve on ci −1 the process held 338 MB resident, 200 MB
    after ``malloc_trim`` (6–25 ms): the solve's freed arrays below glibc's mmap threshold stay in the
    heap otherwise, and the next solve starts from there.  Called after each solve of ≥ 1 s."""
    global _libc
    if _libc is None:
        try:
            _libc = ctypes.CDLL("libc.so.6")
            _libc.malloc_trim  # noqa: B018 — glibc only
        except (OSError, AttributeError):
            _libc = False
    if _libc:
        _libc.malloc_trim(0)


_libc: Any = None


def _solve_job_versioned(job: Job) -> tuple[dict, dict, dict, bytes | None, str]:
    """``solve_job`` plus the code version of the job's solver on this worker (checked by the submitter)."""
    return (*solve_job(job), code_version(job.solver))


def _worker_init(parent: int) -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    exit_with_parent(parent)


class LocalExecutor:
    """Solves here: serially for ``n_workers == 1`` (or a batch of one), else in a process pool.

    A serial run solves each job for which ``isolate(job)`` holds (default ``repro.job_process.heavy``:
    the large solves) in a spawned child process of its own, whose memory goes back to the system when
    it exits, and the others in this process (issue 22); ``isolate=None``: every job here.

    NOTE: spawn, not fork: a worker forked after a threaded solve in this process can deadlock (GNU
    OpenMP is not fork-safe; see ``repro.extremes.run_extreme``).  Workers ignore Ctrl-C (the parent
    reports it) and exit when the parent dies.  A pool is started per batch, as ``run_jobs`` did.
    """

    def __init__(self, n_workers: int = 1, isolate: Callable[[Job], bool] | None = heavy) -> None:
        self.n_workers = int(n_workers)
        self.isolate = isolate

    def run_batch(self, batch: list[Job], finish: Finish, start: Start | None = None) -> None:
        if self.n_workers > 1 and len(batch) > 1:
            batch = _started(batch, start)
            with single_threaded_children(), \
                    ProcessPoolExecutor(max_workers=self.n_workers, mp_context=mp.get_context("spawn"),
                                        initializer=_worker_init, initargs=(os.getpid(),)) as pool:
                futures = {pool.submit(solve_job, j): j for j in batch}
                for fut in as_completed(futures):
                    finish(futures[fut], *fut.result())
            return
        for i, job in enumerate(batch):
            last = last_of_kind(batch, i)
            if start is not None and not start(job):
                if last:  # what this process's earlier jobs of the run keep
                    get_solver(job.solver).release_caches()
                continue
            if self.isolate is not None and self.isolate(job):
                out = solve_in_child(solve_job, job)
                if last:  # what this process's earlier jobs of the run keep
                    get_solver(job.solver).release_caches()
            else:
                out = solve_job(job, release_caches=last)
            finish(job, *out)

    def close(self) -> None:
        """Nothing to release (a pool lives for one batch)."""

    def __repr__(self) -> str:
        return f"LocalExecutor(n_workers={self.n_workers})"


def _distributed() -> Any:
    """The ``distributed`` module, or ``ExecutorError`` naming the extra that installs it."""
    try:
        import distributed
    except ImportError:
        raise MissingExtra('--executor dask needs the optional extra "distributed": '
                            'pip install -e ".[distributed]"') from None
    return distributed


class DaskExecutor:
    """Solves on Dask: a ``LocalCluster`` of ``n_workers`` single-threaded worker processes, or the
    cluster whose scheduler is at ``scheduler`` (``tcp://host:8786``, a scheduler file path ending in
    ``.json``).

    The client is started on the first batch and kept for every later batch of the sweep; ``close()``
    (or leaving a ``with`` block) shuts down a cluster this executor started, never a remote one.

    Parameters
    ----------
    scheduler : address of a running scheduler; None: start a LocalCluster.
    n_workers : workers of the LocalCluster (ignored with ``scheduler``).
    processes : LocalCluster workers as processes (True) or threads of this process (False: for tests
        whose monkeypatched solver must be seen by the workers).
    client : an existing ``distributed.Client`` to use (not closed by ``close``).
    """

    def __init__(self, scheduler: str | None = None, n_workers: int = 2, processes: bool = True,
                 client: Any = None) -> None:
        self.scheduler, self.n_workers, self.processes = scheduler, int(n_workers), processes
        self._client, self._owned_client, self._cluster = client, False, None

    @property
    def client(self) -> Any:
        """The ``distributed.Client``, started on first use."""
        if self._client is None:
            distributed = _distributed()
            try:
                if self.scheduler:
                    kw = scheduler_kwargs(self.scheduler)  # spelling and file checked before connecting
                    self._client = distributed.Client(**kw)  # waits distributed.comm.timeouts.connect (30 s)
                else:
                    # NOTE: no dashboard (a fixed port collides with other users' clusters on one machine);
                    # one thread per worker: the solves use their own BLAS/OpenMP threads.  The workers are
                    # spawned with Ctrl-C ignored: the terminal sends SIGINT to the whole process group, and
                    # each worker printed a 34-line KeyboardInterrupt traceback; this process reports it.
                    with _children_ignore_sigint():
                        self._cluster = distributed.LocalCluster(
                            n_workers=self.n_workers, threads_per_worker=1, processes=self.processes,
                            dashboard_address=None, silence_logs=40)
                    self._client = distributed.Client(self._cluster)
            except (OSError, TimeoutError, ValueError) as exc:
                self.close()
                where = f"the Dask scheduler at {self.scheduler}" if self.scheduler else "a Dask LocalCluster"
                raise ExecutorError(f"cannot connect to {where}: {exc}") from None
            self._owned_client = True
        return self._client

    def run_batch(self, batch: list[Job], finish: Finish, start: Start | None = None) -> None:
        batch = _started(batch, start)
        if not batch:
            return
        distributed = _distributed()
        client = self.client
        self._versions: dict[str, str] = {}  # this process's code version per solver, hashed once a batch
        # pure=False and a unique key: a resubmitted job is solved again, never taken from a cache
        futures = {client.submit(_solve_job_versioned, j, pure=False,
                                 key=f"solve-{j.solver}-{j.scene.key()}-{j.resolution.key()}-"
                                     f"{os.urandom(4).hex()}"): j
                   for j in batch}
        try:
            for fut in distributed.as_completed(list(futures)):
                job = futures[fut]
                # NOTE: only the future's outcome is interpreted here; an error of ``finish`` (a full
                # disk) propagates as it is, as with the local executor
                finish(job, *self._outcome(job, fut, distributed, code_version, job_error_row))
        finally:
            try:
                with _quiet_loggers():  # after a Ctrl-C or a lost scheduler its complaints are expected
                    client.cancel([f for f in futures if not f.done()])
            except Exception:  # noqa: BLE001 — the cluster may be gone already; nothing left to cancel
                pass

    def _outcome(self, job: Job, fut: Any, distributed: Any, code_version: Callable[[str], str],
                 job_error_row: Callable[[Job, str], dict]) -> tuple[dict, dict, dict, bytes | None]:
        """``(row, profiles, fields, packed solution)`` of a finished future; a job that killed its workers
        becomes an error row; a lost cluster or a worker that cannot run our code raises ``ExecutorError``."""
        try:
            row, prof, fields, packed, worker_version = fut.result()
        except distributed.KilledWorker as exc:
            # the job killed every worker it was given: a crash of the solve itself (memory, a segfault
            # in native code), recorded like any other failed solve so that the sweep goes on
            n = 1 + int(_config("distributed.scheduler.allowed-failures", 3))
            return job_error_row(job, f"KilledWorker: {n} Dask workers died running this scene (out of "
                                      f"memory? a crash in native code?): {exc}"), {}, {}, None
        except (*_cancelled_errors(distributed), OSError) as exc:
            raise ExecutorError(f"lost the Dask cluster ({type(exc).__name__}: {exc}); finished rows are "
                                f"kept, rerun to resume") from None
        except Exception as exc:  # noqa: BLE001 — solve_and_observe catches solver errors: this is the worker
            raise ExecutorError(f"a Dask worker failed outside the solve of {job.label().strip()} "
                                f"({type(exc).__name__}: {exc}): are the workers running this checkout "
                                f"(pip install -e . on them)? Finished rows are kept") from None
        expected = (self._versions.get(job.solver)
                    or self._versions.setdefault(job.solver, code_version(job.solver)))
        if worker_version != expected:
            raise ExecutorError(f"a Dask worker runs {job.solver} code version {worker_version}, this "
                                f"process {expected}: install the same checkout on the workers (finished "
                                f"rows are kept)")
        return row, prof, fields, packed

    def close(self) -> None:
        """Close the client (and shut down the LocalCluster) this executor started, with the cluster's
        loggers silenced: after a Ctrl-C or a lost scheduler their shutdown errors (workers killed
        mid-solve, comms closed) are expected, and the command's one line says what happened."""
        with _quiet_loggers():
            try:
                if self._owned_client and self._client is not None:
                    self._client.close()
                if self._cluster is not None:
                    self._cluster.close()
            except (OSError, TimeoutError, RuntimeError):  # a scheduler already gone: nothing to close
                pass
        self._client, self._cluster, self._owned_client = None, None, False

    def __enter__(self) -> DaskExecutor:
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()

    def __repr__(self) -> str:
        where = self.scheduler or f"LocalCluster(n_workers={self.n_workers}, processes={self.processes})"
        return f"DaskExecutor({where})"


def _cancelled_errors(distributed: Any) -> tuple[type[BaseException], ...]:
    """The exceptions of a future cancelled because its scheduler is gone: ``FuturesCancelledError``
    (distributed < 2026.11), ``FutureCancelledError`` (2026.11 on), both ``concurrent.futures``'
    ``CancelledError``, which is also caught, whatever the next release calls it."""
    names = ("FuturesCancelledError", "FutureCancelledError", "CancelledError")
    found = tuple(getattr(distributed.client, n) for n in names if hasattr(distributed.client, n))
    return (*found, concurrent.futures.CancelledError)


def scheduler_kwargs(scheduler: str) -> dict[str, str]:
    """``distributed.Client`` keywords for ``--scheduler``: a scheduler file (``*.json``, or any
    existing file) or an address ``[protocol://]host:port``.  A missing or unreadable file or a
    malformed address raises ``ExecutorError`` at once (``Client`` waited forever for a missing file,
    and raised a bare ValueError for an address without a port)."""
    path = Path(scheduler).expanduser()
    if scheduler.endswith(".json") or path.is_file():
        if not path.is_file():
            raise ExecutorError(f"scheduler file {path} not found: start the scheduler with `dask scheduler "
                                f"--scheduler-file {path}`, or pass its address (tcp://host:8786)")
        try:
            address = json.loads(path.read_text()).get("address")
        except (OSError, ValueError, AttributeError) as exc:
            raise ExecutorError(f"scheduler file {path} is not a Dask scheduler file "
                                f"({type(exc).__name__}: {exc})") from None
        if not isinstance(address, str) or not address:
            raise ExecutorError(f"scheduler file {path} names no scheduler address (no \"address\" key)")
        return {"scheduler_file": str(path)}
    from distributed.comm.addressing import parse_address, parse_host_port

    try:
        scheme, loc = parse_address(scheduler)
        if scheme in ("tcp", "tls", "ws", "wss"):
            host, _ = parse_host_port(loc)
            if not host or any(c.isspace() for c in host):
                raise ValueError(f"no host name in {scheduler!r}")
    except ValueError as exc:
        raise ExecutorError(f"--scheduler {scheduler!r} is neither a Dask scheduler address "
                            f"(tcp://host:8786) nor a scheduler file (*.json): {exc}") from None
    return {"address": scheduler}


@contextlib.contextmanager
def _quiet_loggers() -> Iterator[None]:
    """While open, the loggers of ``distributed`` (and of the event loop under it) print nothing."""
    names = ["distributed", "tornado", "asyncio"]
    names += [n for n in logging.root.manager.loggerDict if n.startswith(("distributed.", "tornado."))]
    loggers = [logging.getLogger(n) for n in names]
    levels = [lg.level for lg in loggers]
    for lg in loggers:
        lg.setLevel(logging.CRITICAL + 1)
    try:
        yield
    finally:
        for lg, level in zip(loggers, levels):
            lg.setLevel(level)


def _config(key: str, default: Any) -> Any:
    import dask

    value = dask.config.get(key, default)
    return default if value is None or (isinstance(value, float) and math.isnan(value)) else value


def make_executor(name: str = "local", n_workers: int = 1, scheduler: str | None = None) -> Executor:
    """The executor ``--executor name`` means: ``local`` (``n_workers`` processes) or ``dask`` (a
    LocalCluster of ``n_workers`` workers, or the cluster at ``scheduler``).  ``ExecutorError`` when
    ``distributed`` is not installed (checked here, before the first solve)."""
    if name == "local":
        if scheduler:
            raise ValueError("--scheduler needs --executor dask")
        return LocalExecutor(n_workers)
    if name == "dask":
        _distributed()
        if scheduler:
            scheduler_kwargs(scheduler)  # a missing file or a malformed address: refused before any work
        return DaskExecutor(scheduler, n_workers)
    raise ValueError(f"executor must be one of {EXECUTORS}, got {name!r}")
