"""A heavy job of a serial run in a child process of its own, so that its memory goes back to the system
when the child exits (issue 22).

A serial run (``repro.executors.LocalExecutor`` with one worker) solves in its own process, and the C
heap keeps much of what a large solve freed (``release_freed_memory`` hands back only part of it): the
ci main job's last large solve, fem wrinkled ci 0 at L̃ = 16 (≈ 1.5 GB alone), stacked on ≈ 0.6 GB that
the earlier solves had left, for a peak of 2.13–2.31 GB.  ``heavy(job)`` tells from the job itself (its
state and triangle budget, ``HEAVY_TRIANGLES``) whether it is one of the large solves; ``solve_in_child``
solves it in a fresh interpreter, one job per child, and returns what ``solve_job`` returned there:
(row, profiles, fields, packed solution).

The child is spawned, not forked (GNU OpenMP is not fork-safe: ``repro.extremes.run_extreme``), and
inherits the environment, so its BLAS and OpenMP libraries start with this process's thread settings
(``solvers.NATIVE_THREADS`` and whatever the user set; not ``single_threaded_children``: OpenBLAS's
thread count changes the last digits of a row) and its row is this process's (tested).  It is started
with Ctrl-C ignored and exits when its parent dies; on Ctrl-C (or SIGTERM) the parent kills it and
reports as always.  A child that dies (killed, out of memory) is a failed job naming how it died.
"""

from __future__ import annotations

import contextlib
import multiprocessing as mp
import os
import signal
import threading
import time
from typing import TYPE_CHECKING, Any, Callable, Iterator

from repro.observe_job import job_error_row

if TYPE_CHECKING:
    from repro.plan import Job

__all__ = ["HEAVY_TRIANGLES", "ARCHIVED_TIERS", "THREAD_VARIABLES", "heavy", "solve_in_child",
           "exit_with_parent", "single_threaded_children", "children_ignore_sigint"]

#: ``(row, profiles, fields, packed solution or None)`` of one job (``repro.executors.solve_job``).
Outcome = tuple[dict, dict, dict, "bytes | None"]

#: A job of these states is heavy from this many triangles on (``Resolution.n_triangles``, whole sheet).
#: NOTE: measured (issue 22; each job alone in a fresh process, peak ``ru_maxrss``, 112 MB of it the
#: imports): fem wrinkled ci 0 at L̃ = 4, 8, 16: 586 MB, 1090 MB, ≈ 1.5 GB (RESULTS_wrinkled_fem.md §13),
#: ci −1 at L̃ = 16 (5430 triangles, as ci 0 at L̃ = 4) 983 MB; dmesh wrinkled ci 0 229–538 MB; dmesh
#: tension field ci +2 (173 750 triangles) 1091 MB.  Below the thresholds, solved in this process: fem
#: buckling ci +1 (the bench's, L̃ = 8) 800 MB, dmesh buckling ci +1 at L̃ = 16 530 MB, fem buckling ci 0
#: at L̃ = 16 487 MB, dmesh tension field ci +1 394 MB, fem's ci +1 292 MB, planar ≤ 275 MB.  In the ci
#: main job that makes 19 heavy jobs (the wrinkled ci 0 solves, 7 per solver; ci −1 at L̃ = 16, one per
#: solver; dmesh's tension field ci +2, 3), and its peak 1.62 GB (was 2.13–2.31 GB): the largest child
#: (fem wrinkled L̃ = 16) and this process alike, whose own peak is now the bench's fem buckling ci +1
#: (800 MB alone; isolating it too would not lower the job's).  A child costs ≈ 2 s to start (loaded).
#: What a child per job loses, the per-process reuse: fem's Hessian structures (``ElementAssembler``)
#: serve only solves on one mesh, among the heavy jobs the 5 fem ci 0 solves at L̃ = 8 (the ε and T̃
#: sweeps), 4 of which now build their 8 structures again, 4.6 CPU s each: with the children ≈ 1 min of
#: the ≈ 20 min job.  fem's ε-chain memo (``wrinkled.eps_chain``) serves only the standard and paper
#: tiers, where each scene of the ε sweep would solve its chain's points itself in a child: 34 class
#: solves per y-class and level for the standard sweep's five scenes instead of 14.  So a job of those
#: tiers (``ARCHIVED_TIERS``, computed once and archived, not by the main job) stays in this process.
HEAVY_TRIANGLES: dict[str, int] = {"wrinkled": 5000, "tension_field": 100_000}
#: Tiers whose jobs are never isolated: their solves share per-process state across a sweep (the ε chain).
ARCHIVED_TIERS = ("standard", "paper")


def heavy(job: Job) -> bool:
    """Whether a serial run solves ``job`` in a child process of its own (``HEAVY_TRIANGLES``; never on
    ``ARCHIVED_TIERS``)."""
    limit = HEAVY_TRIANGLES.get(job.scene.state)
    if limit is None or job.resolution.tier in ARCHIVED_TIERS:
        return False
    return job.resolution.n_triangles(job.scene.L) >= limit


def _child(conn: Any, solve: Callable[[Job], Outcome], job: Job, parent: int) -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # already ignored from its start; also if not
    exit_with_parent(parent)
    try:
        out: tuple[str, Any] = ("done", solve(job))
    except BaseException as exc:  # noqa: BLE001 — anything the solve did not catch: a failed job
        out = ("raised", f"{type(exc).__name__}: {exc}")
    try:
        conn.send(out)
    except Exception as exc:  # noqa: BLE001 — a result that does not pickle: say so, not "it died"
        conn.send(("raised", f"its result could not be sent back ({type(exc).__name__}: {exc})"))
    conn.close()


def exit_with_parent(parent: int, period: float = 0.5) -> None:
    """Exit this process as soon as its parent is gone (SIGKILL or SIGTERM of the parent leaves no
    orphan solving on): a daemon thread polls the parent's pid."""

    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(period)
        os._exit(1)

    threading.Thread(target=watch, daemon=True).start()


#: Thread counts of the BLAS/OpenMP libraries (``repro.executors``: 1 for pool workers).
THREAD_VARIABLES = ("OMP_NUM_THREADS", "OMP_THREAD_LIMIT", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")
#: This process's thread variables as they were when it started (imported): a child gets these, not what
#: ``os.environ`` holds later.  NOTE: measured: Dask's Nanny (a LocalCluster in this process) does
#: ``os.environ.update(pre-spawn-environ)``, leaving OMP/MKL/OPENBLAS_NUM_THREADS = 1 here, and a child
#: spawned after it ran OpenBLAS on one thread: its fem row differed from this process's in the last
#: digits (the full test suite, where the Dask tests run first).
_START_THREADS = {k: os.environ.get(k) for k in THREAD_VARIABLES}


@contextlib.contextmanager
def single_threaded_children() -> Iterator[None]:
    """While open, processes started from here get one BLAS/OpenMP thread (``THREAD_VARIABLES`` = 1
    where the user has not set them); this process's own libraries, loaded already, are not affected.

    NOTE: measured (benchmarks/RESULTS_wrinkled_fem.md, section 9): two workers on two cores factor the
    fem wrinkled ci 0 Hessian under CHOLMOD in 0.21 s each on one OpenBLAS thread, 0.22–0.23 s on two."""
    added = [k for k in THREAD_VARIABLES if k not in os.environ]
    os.environ.update({k: "1" for k in added})
    try:
        yield
    finally:
        for k in added:
            os.environ.pop(k, None)


@contextlib.contextmanager
def _start_thread_settings() -> Iterator[None]:
    """While open, ``os.environ``'s thread variables are this process's at its start (``_START_THREADS``)."""
    now = {k: os.environ.get(k) for k in THREAD_VARIABLES}

    def put(values: dict[str, str | None]) -> None:
        for k, v in values.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v

    put(_START_THREADS)
    try:
        yield
    finally:
        put(now)


def solve_in_child(solve: Callable[[Job], Outcome], job: Job, exit_wait: float = 60.0) -> Outcome:
    """``solve(job)`` in a spawned child process (``solve``: a module-level function, sent by name).

    A child that dies before it has sent its result, or whose solve raises, gives an error row (status
    "error") saying so, with the seconds it ran.  On any exception here (Ctrl-C) the child is killed
    before it propagates; a child that has sent its result is given ``exit_wait`` s to exit."""
    ctx = mp.get_context("spawn")
    receive, send = ctx.Pipe(duplex=False)
    proc = ctx.Process(target=_child, args=(send, solve, job, os.getpid()), name=f"repro-job-{job.solver}")
    t0 = time.perf_counter()
    with children_ignore_sigint(), _start_thread_settings():  # a Ctrl-C while the child imports would
        proc.start()  # print its traceback; the child's BLAS threads are this process's
    send.close()  # the child holds the only write end: its exit is an end of file here
    try:
        try:
            status, value = receive.recv()  # a Ctrl-C interrupts the wait (KeyboardInterrupt)
        except (EOFError, OSError):  # no result, or half of one: the child died
            status, value = "died", None
        proc.join(exit_wait)
    finally:
        receive.close()
        if proc.is_alive():
            proc.kill()
            proc.join()
    if status == "done":
        return value
    wall = time.perf_counter() - t0
    if status == "raised":
        return job_error_row(job, f"in its child process: {value}", wall), {}, {}, None
    code = proc.exitcode
    how = (f"killed by {signal.Signals(-code).name}: out of memory, or killed?"
           if code is not None and code < 0 else f"exit code {code}: its error is on stderr")
    return job_error_row(job, f"the child process solving this job died before it returned a result "
                              f"({how})", wall), {}, {}, None


@contextlib.contextmanager
def children_ignore_sigint() -> Iterator[None]:
    """While open, SIGINT is ignored here, so that processes spawned meanwhile inherit SIG_IGN (Python
    keeps an ignored SIGINT ignored); this process's handler is restored on leaving.  Only in the main
    thread (elsewhere signals cannot be set, and nothing changes)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous if previous is not None else signal.default_int_handler)
