"""Optional accelerators (issue 22): a run says once at its start which are missing, what that costs and
what installs them; without matplotlib the report's Figures section says why it is empty; the README's
two set-up commands both run the set-up script, and .ci/run runs the README's test command exactly."""

from __future__ import annotations

import re
from pathlib import Path

import pandas as pd
import pytest

from repro import accelerators as A
from repro import cli
from repro import report as R
from repro.results import Store

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture
def machine(monkeypatch):
    """Set what this machine has: machine(cholmod=..., blas=..., matplotlib=...)."""
    def set_(cholmod: bool = True, blas: str | None = "openblas", matplotlib: bool = True) -> None:
        monkeypatch.setattr(A, "has_cholmod", lambda: cholmod)
        monkeypatch.setattr(A, "cholmod_blas", lambda: blas if cholmod else None)
        monkeypatch.setattr(A, "has_matplotlib", lambda: matplotlib)
    return set_


def test_nothing_missing_says_nothing(machine):
    machine()
    assert A.missing() == [] and A.start_note() == "" and A.figures_missing() == ""


def test_no_cholmod_says_cost_and_command(machine):
    machine(cholmod=False)
    (m,) = A.missing()
    line = A.start_note()
    assert "\n" not in line and line.startswith("note: no CHOLMOD")
    # the measured cost, with where it was measured, and the command that installs it
    assert "1.15 s against 0.24 s" in line and "Sparse solver" in line and "23.5 min" in line
    assert "install: .ci/setup" in line and "scikit-sparse==0.4.16" in line


def test_reference_blas_under_cholmod(machine):
    machine(blas="reference")
    (m,) = A.missing()
    assert m is A.OPENBLAS
    assert "0.59 s against 0.25 s" in m.line() and "RESULTS_wrinkled_fem.md" in m.line()
    assert "libopenblas0-pthread" in m.line()
    machine(blas=None)  # the BLAS cannot be told (not Linux): no guess
    assert A.missing() == []


def test_matplotlib_only_for_commands_that_draw(machine):
    machine(matplotlib=False)
    assert A.missing(figures=False) == []
    assert [m.name for m in A.missing(figures=True)] == ["matplotlib"]
    assert 'pip install -e ".[figures]"' in A.start_note(figures=True)


def test_cholmod_blas_reads_this_process():
    """Where CHOLMOD is installed on Linux, its BLAS is named (here: whatever .ci/setup left)."""
    if not A.has_cholmod():
        pytest.skip("CHOLMOD not installed")
    assert A.cholmod_blas() in ("openblas", "reference", None)


def test_run_says_it_once_at_its_start_and_closes_with_peak_memory(tmp_path, machine, monkeypatch, capsys):
    import repro.run

    machine(cholmod=False)
    seen = []

    def fake_run(*a, **kw):  # the note is out before the first solve
        seen.append(capsys.readouterr().err)
        return pd.DataFrame(columns=["claim", "solver", "verdict", "value", "uncertainty", "wall_time"])

    monkeypatch.setattr(repro.run, "run", fake_run)
    assert cli.main(["run", "-k", "fem and plane_poisson", "--results", str(tmp_path)]) == 0
    assert seen[0].count("note: no CHOLMOD") == 1
    err = capsys.readouterr().err
    m = re.search(r"run done in \d+ s; peak resident memory (\d+\.\d\d) GB", err)
    assert m and 0.01 < float(m.group(1)) < 100, err
    assert "note:" not in err  # once only
    # a command that opens the store more than once (``all``) still says it once
    args = cli._parser().parse_args(["run", "--results", str(tmp_path)])
    cli._open_store(args, write=True)
    cli._open_store(args, write=True)
    assert capsys.readouterr().err.count("note: no CHOLMOD") == 1


def test_usage_error_stays_one_line(machine, capsys):
    machine(cholmod=False, matplotlib=False)
    assert cli.main(["run", "-k", "no_such_claim"]) == cli.EXIT_USAGE
    assert "\n" not in capsys.readouterr().err.strip()


def test_report_without_matplotlib_says_why_figures_are_empty(tmp_path, machine, capsys):
    machine(matplotlib=False)
    figs, failed = R._figures(Store(tmp_path / "ci", tier="ci"), tmp_path / "out")
    assert figs == [] and len(failed) == 1
    assert "matplotlib is not installed" in failed[0] and 'pip install -e ".[figures]"' in failed[0]
    assert "matplotlib is not installed" in capsys.readouterr().err


# -- the set-up script -------------------------------------------------------------------------------------
def _setup_commands() -> list[str]:
    text = (ROOT / "README.md").read_text()
    section = text.split("## Set-up", 1)[1].split("\n## ", 1)[0]
    block = section.split("```bash", 1)[1].split("```", 1)[0]
    return [ln for ln in block.splitlines() if ln.strip() and not ln.lstrip().startswith("#")]


def test_both_readme_commands_run_the_setup_script():
    cmds = _setup_commands()
    assert len(cmds) == 2, cmds
    assert all(c.startswith(".ci/setup && ") for c in cmds), cmds
    assert (ROOT / ".ci" / "setup").stat().st_mode & 0o111  # executable


def test_ci_runs_the_readme_test_command_exactly():
    test_command = _setup_commands()[1]
    lines = [ln.strip() for ln in (ROOT / ".ci" / "run").read_text().splitlines()]
    assert test_command in lines
    assert not any("apt-get" in ln for ln in lines if not ln.startswith("#"))  # the set-up script's job
