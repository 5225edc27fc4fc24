"""The command line: options do what they say or refuse; user errors are one line with their exit code.

Most tests call ``repro.cli.main`` in-process with the parts that solve replaced by fakes; the last
ones run ``python -m repro`` for real on the cheapest selection (planar fem scenes on ``ci``).
"""

from __future__ import annotations

import errno
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest

from repro import cli
from repro.results import EXTREME_KEYS, WORK_PRECISION_KEYS, Store

ROOT = Path(__file__).resolve().parents[2]


def _err(capsys) -> str:  # type: ignore[no-untyped-def]
    return capsys.readouterr().err.strip()


# -- options out of range ------------------------------------------------------------------------------
@pytest.mark.parametrize("value", ["0", "-1", "inf", "nan", "-inf", "soon"])
def test_timeout_out_of_range_is_refused(value, capsys, tmp_path):
    assert cli.main(["extremes", f"--timeout={value}", "--results", str(tmp_path)]) == cli.EXIT_USAGE
    err = _err(capsys)
    assert "\n" not in err and "--timeout" in err and "> 0" in err and "'none'" in err
    assert not (tmp_path / "ci").exists()  # refused before anything ran


def test_timeout_none_means_no_limit():
    from repro.extremes import check_timeout

    assert cli._parser().parse_args(["extremes", "--timeout", "none"]).timeout is None
    assert cli._parser().parse_args(["all", "--timeout", "2.5"]).timeout == 2.5
    check_timeout(None)
    for bad in (0, -1.0, float("inf"), float("nan")):
        with pytest.raises(ValueError, match="timeout must be > 0"):
            check_timeout(bad)


@pytest.mark.parametrize("value", ["0", "-2", "1.5", "many"])
def test_jobs_below_one_is_refused(value, capsys):
    assert cli.main(["run", "--jobs", value]) == cli.EXIT_USAGE
    err = _err(capsys)
    assert "\n" not in err and "--jobs" in err and "≥ 1" in err


def test_repeated_k_is_combined_with_and(capsys):
    assert cli.main(["list", "-k", "plane", "-k", "poisson"]) == 0
    ids = [line.split()[0] for line in capsys.readouterr().out.splitlines()]
    assert ids == ["plane_poisson_contraction"]
    assert cli.main(["list", "-k", "poisson", "-k", "threshold"]) == cli.EXIT_USAGE
    assert "selected no claim" in _err(capsys)


def test_malformed_k_is_a_usage_error(capsys):
    assert cli.main(["list", "-k", "(plane"]) == cli.EXIT_USAGE
    assert "-k" in _err(capsys)


@pytest.mark.parametrize("argv, words", [(["report", "-k", "fem"], "report renders every stored result"),
                                         (["report", "--solver", "fem"], "takes no -k/--solver"),
                                         (["all", "-k", "fem"], "all runs every part")])
def test_options_a_command_cannot_honour_are_refused(argv, words, capsys, tmp_path):
    assert cli.main(argv + ["--results", str(tmp_path)]) == cli.EXIT_USAGE
    assert words in _err(capsys)


def test_help_documents_the_exit_codes(capsys):
    assert cli.main(["--help"]) == 0
    out = capsys.readouterr().out
    assert "130" in out and "disk full" in out and "(a) and (b)" in out


# -- the results folder --------------------------------------------------------------------------------
def test_results_naming_a_file(capsys, tmp_path):
    f = tmp_path / "results.txt"
    f.write_text("not a folder")
    for cmd in (["run", "-k", "fem and plane_poisson"], ["report"], ["extremes", "-k", "planar_nu_zero"]):
        assert cli.main(cmd + ["--results", str(f)]) == cli.EXIT_RESULTS
        err = _err(capsys)
        assert "\n" not in err and f"--results {f} is a file" in err


def test_report_without_results(capsys, tmp_path):
    assert cli.main(["report", "--results", str(tmp_path / "nowhere")]) == cli.EXIT_RESULTS
    assert "no results folder" in _err(capsys)
    (tmp_path / "empty" / "ci").mkdir(parents=True)
    assert cli.main(["report", "--results", str(tmp_path / "empty")]) == cli.EXIT_RESULTS
    assert "nothing stored in" in _err(capsys)


def test_read_only_results_folder_is_refused_before_solving(capsys, tmp_path, monkeypatch):
    import repro.run

    monkeypatch.setattr(repro.run, "run", lambda *a, **k: pytest.fail("solved despite a read-only folder"))
    real_open = os.open

    def read_only(path, *a, **k):  # type: ignore[no-untyped-def]
        if str(path).endswith(".lock"):  # what a read-only folder does to a non-root user
            raise PermissionError(errno.EACCES, "Permission denied", str(path))
        return real_open(path, *a, **k)

    monkeypatch.setattr(os, "open", read_only)
    assert cli.main(["run", "-k", "fem and plane_poisson", "--results", str(tmp_path)]) == cli.EXIT_RESULTS
    err = _err(capsys)
    assert "\n" not in err and f"cannot write into results folder {tmp_path / 'ci'}" in err


def test_table_of_another_tier_is_refused(capsys, tmp_path):
    ci = Store(tmp_path / "ci")
    ci.write_claims(pd.DataFrame([{"claim": "plane_poisson_contraction", "solver": "fem",
                                   "verdict": "PASS"}]))
    (tmp_path / "standard").mkdir()
    shutil.copy(ci.claims_path, tmp_path / "standard" / "claims.csv")
    assert cli.main(["report", "--tier", "standard", "--results", str(tmp_path)]) == cli.EXIT_RESULTS
    err = _err(capsys)
    assert "standard/claims.csv holds rows of tier 'ci'" in err and "tier 'standard'" in err


def test_full_disk_is_one_line_and_keeps_rows(capsys, tmp_path, monkeypatch):
    import repro.run

    def run_filling_the_disk(expr, tier, solvers, base, jobs, quiet):  # type: ignore[no-untyped-def]
        store = Store(Path(base) / tier)
        store.put({"key": "done", "solver": "fem"})

        def full(fd):  # type: ignore[no-untyped-def]
            raise OSError(errno.ENOSPC, "No space left on device")

        monkeypatch.setattr(os, "fsync", full)
        store.put({"key": "next", "solver": "fem"})

    monkeypatch.setattr(repro.run, "run", run_filling_the_disk)
    assert cli.main(["run", "-k", "fem and plane_poisson", "--results", str(tmp_path)]) == cli.EXIT_DISK_FULL
    monkeypatch.undo()
    err = _err(capsys)
    assert "\n" not in err
    assert f"no space left on the device writing {tmp_path / 'ci' / 'observations.csv'}" in err
    assert list(Store(tmp_path / "ci").observations(latest=False).key) == ["done"]


def test_nearly_full_disk_is_refused_before_solving(capsys, tmp_path, monkeypatch):
    import repro.run

    monkeypatch.setattr(repro.run, "run", lambda *a, **k: pytest.fail("solved on a full disk"))
    monkeypatch.setattr(Store, "free_bytes", lambda self: 1000)
    assert cli.main(["run", "-k", "fem and plane_poisson", "--results", str(tmp_path)]) == cli.EXIT_DISK_FULL
    assert "no space left" in _err(capsys)


def test_ctrl_c_is_one_line(capsys, tmp_path, monkeypatch):
    import repro.run

    def interrupted(*a, **k):  # type: ignore[no-untyped-def]
        raise KeyboardInterrupt

    monkeypatch.setattr(repro.run, "run", interrupted)
    argv = ["run", "-k", "fem and plane_poisson", "--results", str(tmp_path)]
    assert cli.main(argv) == cli.EXIT_INTERRUPTED
    assert _err(capsys) == "interrupted; finished rows are kept, rerun to resume"


# -- bench and extremes merge, and honour -k / --solver ------------------------------------------------
def _wp_row(solver: str, state: str, level: int, value: float) -> dict:
    return {"solver": solver, "state": state, "observable": "U", "level": level, "value": value}


def test_bench_of_one_solver_keeps_the_other_solvers_rows(capsys, tmp_path, monkeypatch):
    import repro.workprecision as W

    store = Store(tmp_path / "ci")
    store.upsert("work_precision", pd.DataFrame([_wp_row("dmesh", "planar", 0, 1.0),
                                                 _wp_row("fem", "planar", 0, 2.0)]), WORK_PRECISION_KEYS)
    seen = {}

    def fake(store, tier, solvers, quiet=False, only=None):  # type: ignore[no-untyped-def]
        seen.update(solvers=solvers, only=only)
        return pd.DataFrame([_wp_row("fem", "planar", 0, 3.0), _wp_row("fem", "planar", 1, 4.0)])

    monkeypatch.setattr(W, "work_precision", fake)
    assert cli.main(["bench", "--solver", "fem", "-k", "planar", "--results", str(tmp_path), "--quiet"]) == 0
    assert seen == {"solvers": ("fem",), "only": "planar"}
    wp = Store(tmp_path / "ci").table("work_precision")
    got = {(r.solver, r.level): r.value for r in wp.itertuples()}
    assert got == {("dmesh", 0): 1.0, ("fem", 0): 3.0, ("fem", 1): 4.0} and set(wp.tier) == {"ci"}


def test_bench_selection_names_series():
    from repro.workprecision import series

    assert series(("fem", "dmesh"), "fem and planar") == [("fem", "planar")]
    assert series(("fem",), "dmesh") == []


def test_bench_empty_selection_is_refused(capsys, tmp_path):
    assert cli.main(["bench", "-k", "nothing_like_this", "--results", str(tmp_path)]) == cli.EXIT_USAGE
    assert "selected no work–precision series" in _err(capsys)


def test_extremes_merge_their_rows_and_honour_k_and_solver(capsys, tmp_path, monkeypatch):
    import repro.extremes as E

    store = Store(tmp_path / "ci")
    store.upsert("extremes", pd.DataFrame([{"extreme": "planar_nu_zero", "solver": "dmesh", "outcome": "ok"},
                                           {"extreme": "planar_square", "solver": "fem", "outcome": "ok"}]),
                 EXTREME_KEYS)
    ran = []

    def fake(ex, solver, tier="ci", timeout=None, start_method="spawn"):  # type: ignore[no-untyped-def]
        ran.append((ex.id, solver, timeout))
        return {"extreme": ex.id, "solver": solver, "outcome": "wrong", "wall_time": 0.1, "detail": "fake"}

    monkeypatch.setattr(E, "run_extreme", fake)
    argv = ["extremes", "-k", "planar_nu_zero or planar_square", "--solver", "fem", "--timeout", "none"]
    assert cli.main(argv + ["--results", str(tmp_path)]) == 0
    assert ran == [("planar_nu_zero", "fem", None), ("planar_square", "fem", None)]
    ext = Store(tmp_path / "ci").table("extremes")
    got = {(r.extreme, r.solver): r.outcome for r in ext.itertuples()}
    assert got == {("planar_nu_zero", "dmesh"): "ok", ("planar_nu_zero", "fem"): "wrong",
                   ("planar_square", "fem"): "wrong"}
    assert set(ext.tier) == {"ci"} and ext[ext.solver == "fem"].code_version.notna().all()


def test_extremes_keep_finished_rows_when_interrupted(capsys, tmp_path, monkeypatch):
    import repro.extremes as E

    def fake(ex, solver, tier="ci", timeout=None, start_method="spawn"):  # type: ignore[no-untyped-def]
        if ex.id == "planar_square":
            raise KeyboardInterrupt
        return {"extreme": ex.id, "solver": solver, "outcome": "ok", "wall_time": 0.1, "detail": ""}

    monkeypatch.setattr(E, "run_extreme", fake)
    argv = ["extremes", "-k", "planar_nu_zero or planar_square", "--solver", "fem",
            "--results", str(tmp_path)]
    assert cli.main(argv) == cli.EXIT_INTERRUPTED
    assert list(Store(tmp_path / "ci").table("extremes").extreme) == ["planar_nu_zero"]


def test_extremes_empty_selection_is_refused(capsys, tmp_path):
    assert cli.main(["extremes", "-k", "no_such_extreme", "--results", str(tmp_path)]) == cli.EXIT_USAGE
    assert "selected no extreme scene" in _err(capsys)


# -- for real: python -m repro -------------------------------------------------------------------------
def _repro(*argv: str, **kw) -> subprocess.CompletedProcess:  # type: ignore[no-untyped-def]
    return subprocess.run([sys.executable, "-m", "repro", *argv], cwd=ROOT, capture_output=True, text=True,
                          timeout=120, **kw)


def test_module_entry_point_errors_are_one_line(tmp_path):
    p = _repro("extremes", "--timeout", "inf", "--results", str(tmp_path))
    assert p.returncode == 2 and len(p.stderr.strip().splitlines()) == 1 and "--timeout" in p.stderr
    f = tmp_path / "file"
    f.write_text("")
    p = _repro("report", "--results", str(f))
    assert p.returncode == 3 and len(p.stderr.strip().splitlines()) == 1 and "Traceback" not in p.stderr


def _sigint_default() -> None:
    """The child as a terminal starts it: SIGINT at its default (a shell's background job, e.g. CI run
    with ``&``, inherits SIGINT ignored, and Python then installs no KeyboardInterrupt handler)."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


@pytest.mark.parametrize("sig, code, word", [(signal.SIGINT, cli.EXIT_INTERRUPTED, "interrupted"),
                                              (signal.SIGTERM, cli.EXIT_TERMINATED, "terminated")])
def test_signal_during_a_real_run(tmp_path, sig, code, word):
    """Ctrl-C (SIGINT to the process group) or SIGTERM after the first finished solve: one line, no
    traceback, the exit code says which, and the finished rows are kept."""
    # NOTE: nine short planar solves (a T̃ sweep on three levels): the signal arrives after the first one,
    # while the others still run, and each returns to Python within a second even on a loaded machine
    proc = subprocess.Popen([sys.executable, "-m", "repro", "run", "-k", "fem and plane_linear_in_load",
                             "--tier", "ci", "--results", str(tmp_path)],
                            cwd=ROOT, stderr=subprocess.PIPE, text=True,
                            start_new_session=True, preexec_fn=_sigint_default)
    assert proc.stderr is not None
    deadline = time.time() + 90
    lines = []
    while time.time() < deadline:
        line = proc.stderr.readline()
        lines.append(line)
        if line.startswith("[") or not line:
            break
    if sig == signal.SIGINT:
        os.killpg(proc.pid, sig)  # what the terminal does
    else:
        proc.send_signal(sig)
    rest = proc.stderr.read()
    assert proc.wait(60) == code, "".join(lines) + rest
    assert "Traceback" not in rest
    assert rest.strip().splitlines()[-1] == f"{word}; finished rows are kept, rerun to resume"
    assert len(Store(tmp_path / "ci").observations()) >= 1
