"""Dask executor errors (issue 22): a missing scheduler file or a malformed address is one line, exit 5,
within seconds (it hung forever / gave a traceback); a lost scheduler does not blame the workers' checkout
whatever distributed calls its cancellation; Ctrl-C reaches no LocalCluster worker (each printed a
34-line traceback) and the cluster's shutdown is silent."""

from __future__ import annotations

import json
import logging
import signal
import threading
import time

import pytest

from repro import cli, execute
from repro.executors import (DaskExecutor, ExecutorError, _cancelled_errors, _children_ignore_sigint,
                             _quiet_loggers, make_executor, scheduler_kwargs)
from repro.plan import Job
from solvers.api import Resolution, Scene

distributed = pytest.importorskip("distributed", reason='the optional extra "distributed" is not installed')

#: Seconds a refused --scheduler may take, in-process (it hung forever on a missing file).
FAST = 15.0


def _main_within(argv: list[str], seconds: float) -> int:
    """``cli.main(argv)`` in a thread; fails the test if it has not returned after ``seconds``."""
    out: dict = {}
    t = threading.Thread(target=lambda: out.update(rc=cli.main(argv)), daemon=True)
    t0 = time.perf_counter()
    t.start()
    t.join(seconds)
    assert "rc" in out, f"cli.main({argv}) still running after {seconds} s"
    assert time.perf_counter() - t0 < seconds
    return out["rc"]


@pytest.mark.parametrize("scheduler,says", [
    ("{tmp}/typo.json", "scheduler file {tmp}/typo.json not found"),
    ("not an address", "neither a Dask scheduler address (tcp://host:8786) nor a scheduler file"),
    ("tcp://two words:8786", "neither a Dask scheduler address"),
    ("{tmp}/garbage.json", "is not a Dask scheduler file"),
    ("{tmp}/empty.json", "names no scheduler address"),
])
def test_bad_scheduler_is_one_line_exit_5_fast(tmp_path, capsys, scheduler, says):
    (tmp_path / "garbage.json").write_text("{not json")
    (tmp_path / "empty.json").write_text(json.dumps({"type": "Scheduler"}))
    argv = ["run", "-k", "fem and plane_poisson", "--results", str(tmp_path / "res"), "--executor", "dask",
            "--scheduler", scheduler.format(tmp=tmp_path), "--quiet"]
    assert _main_within(argv, FAST) == cli.EXIT_EXECUTOR
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "Traceback" not in err, err
    assert err.startswith("error: ") and says.format(tmp=tmp_path) in err, err
    assert not (tmp_path / "res").exists()  # refused before anything was planned or written


def test_good_scheduler_spellings_pass(tmp_path):
    f = tmp_path / "scheduler.json"
    f.write_text(json.dumps({"type": "Scheduler", "address": "tcp://10.0.0.1:8786"}))
    assert scheduler_kwargs(str(f)) == {"scheduler_file": str(f)}
    for address in ("tcp://head:8786", "head:8786", "tls://10.0.0.1:8786", "inproc://10.0.0.1/1/2"):
        assert scheduler_kwargs(address) == {"address": address}
    assert isinstance(make_executor("dask", 2, "tcp://head:8786"), DaskExecutor)  # no connection yet


class _Cancelled:
    def __init__(self, exc: BaseException) -> None:
        self.exc = exc

    def result(self):  # type: ignore[no-untyped-def]
        raise self.exc


@pytest.mark.parametrize("name", ["FutureCancelledError", "FuturesCancelledError", "CancelledError"])
def test_lost_scheduler_does_not_blame_the_checkout(name):
    """distributed 2026.11 raises FutureCancelledError where older ones raised FuturesCancelledError:
    either is a lost cluster, not a worker on other code."""
    cls = getattr(distributed.client, name, None)
    if cls is None:
        pytest.skip(f"distributed {distributed.__version__} has no {name}")
    assert cls in _cancelled_errors(distributed)
    exc = {"FutureCancelledError": lambda: cls("solve-fem-1", "scheduler-connection-lost"),
           "FuturesCancelledError": lambda: cls([]), "CancelledError": lambda: cls("lost")}[name]()
    ex = DaskExecutor()
    ex._versions = {}
    job = Job("fem", Scene(), Resolution("ci", -2))
    with pytest.raises(ExecutorError, match="lost the Dask cluster") as info:
        ex._outcome(job, _Cancelled(exc), distributed, lambda s: "mine", execute.job_error_row)
    assert "checkout" not in str(info.value)


def test_spawned_children_ignore_ctrl_c_and_the_handler_comes_back():
    import subprocess
    import sys

    before = signal.getsignal(signal.SIGINT)
    with _children_ignore_sigint():
        assert signal.getsignal(signal.SIGINT) == signal.SIG_IGN
        code = "import signal; print(signal.getsignal(signal.SIGINT) == signal.SIG_IGN)"
        child = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert child.stdout.strip() == "True"
    assert signal.getsignal(signal.SIGINT) is before


def test_cluster_loggers_silenced_on_shutdown_then_restored(caplog):
    lg = logging.getLogger("distributed.nanny")
    lg.setLevel(logging.WARNING)
    with _quiet_loggers():
        assert not lg.isEnabledFor(logging.CRITICAL)
        assert not logging.getLogger("distributed").isEnabledFor(logging.CRITICAL)
    assert lg.level == logging.WARNING


@pytest.mark.slow
def test_local_cluster_workers_ignore_ctrl_c():
    """The terminal's Ctrl-C goes to the whole process group: the LocalCluster's worker processes must
    ignore it (this process reports the interrupt in one line and shuts them down).

    NOTE: Python's own handler is installed first: a test run started in the background of a
    non-interactive shell (``nohup … &``) inherits SIGINT ignored, and the check is that the executor
    leaves this process's handler alone, whatever the launch."""
    inherited = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        with DaskExecutor(n_workers=1, processes=True) as ex:
            seen = ex.client.run(lambda: signal.getsignal(signal.SIGINT) == signal.SIG_IGN)
            assert list(seen.values()) == [True]
            assert signal.getsignal(signal.SIGINT) is signal.default_int_handler
    finally:
        signal.signal(signal.SIGINT, inherited)
