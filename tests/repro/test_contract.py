"""The contract of ``solvers/api.py`` is the only way the harness learns about a solver: every solver
satisfies the ``Solver`` protocol, and the harness reads no other attribute of a solver object."""

from __future__ import annotations

import ast
import typing
from pathlib import Path

import pytest

import repro
from repro import observe_job
from solvers import SOLVER_NAMES, get_solver
from solvers.api import STATES, Solution, Solver

REPRO = Path(repro.__file__).resolve().parent
#: What the protocol declares (its annotations and methods).
CONTRACT = set(typing.get_type_hints(Solver)) | {"solve"}


@pytest.mark.parametrize("name", SOLVER_NAMES)
def test_every_solver_satisfies_the_protocol(name):
    s = get_solver(name)
    assert isinstance(s, Solver)
    assert s.name == name and isinstance(s.unavailable, str)
    assert isinstance(s.small_strain, bool)
    assert set(s.states) <= set(STATES) and (not s.unavailable or not s.states)
    assert all(isinstance(v, int) and k in STATES for k, v in dict(s.ladder_shift).items())


class Audited:
    """A solver that records every attribute the harness reads from it."""

    def __init__(self, real: Solver, seen: set[str]) -> None:
        self._real, self._seen = real, seen

    def __getattr__(self, attr: str):  # type: ignore[no-untyped-def]
        self._seen.add(attr)
        return getattr(self._real, attr)


def test_the_harness_reads_only_the_protocol(tmp_path, monkeypatch):
    """Plan, solve, evaluate and judge two claims (a planar one and one with a reference state), list
    the extremes and the work–precision jobs, through audited solvers."""
    import repro.cli as cli
    import repro.evaluate as evaluate
    import repro.execute as execute
    import repro.extremes as extremes
    import repro.plan as plan
    import repro.workprecision as workprecision
    from repro import run as R

    seen: set[str] = set()
    cache = {n: Audited(get_solver(n), seen) for n in SOLVER_NAMES}
    mods = [m for m in (cli, evaluate, execute, observe_job, extremes, plan, workprecision, R)
            if hasattr(m, "get_solver")]
    for m in mods:
        monkeypatch.setattr(m, "get_solver", lambda n: cache[n])
    monkeypatch.setattr(plan, "LADDER", (-4, -3, -2))  # coarse: the plumbing is tested, not the numbers
    R.run("plane_linear_in_load or tft_energy_below_plane", tier="ci", base=tmp_path, quiet=True)
    assert extremes.select_extremes(SOLVER_NAMES) and workprecision.series(SOLVER_NAMES)
    assert cli._list(None, SOLVER_NAMES) == 0
    assert seen, "the audit saw nothing: the harness no longer goes through get_solver?"
    assert seen <= CONTRACT, (f"the harness reads {sorted(seen - CONTRACT)} of a solver, "
                              "outside solvers.api.Solver")


def test_no_getattr_on_solvers_in_the_harness():
    """No ``getattr(<solver>, …)`` in repro/: an attribute the protocol lacks must be added to it."""
    offenders = []
    for path in sorted(REPRO.rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Call) and getattr(node.func, "id", None) in ("getattr", "hasattr"):
                target = ast.unparse(node.args[0]) if node.args else ""
                if "solver" in target.lower():
                    offenders.append(f"{path.relative_to(REPRO.parent)}:{node.lineno}: {ast.unparse(node)}")
    assert not offenders, "\n".join(offenders)


def test_solution_fields_are_typed():
    """Every field the harness may read from a Solution is declared (no free-form scalars)."""
    hints = typing.get_type_hints(Solution)
    for name in ("reference_planar_energy", "certificate", "branches", "h_across", "rows_needed",
                 "diagnostics", "sample_stress", "sample_displacement", "spectrum", "confinement"):
        assert name in hints, name


def test_a_saddle_is_left_only_when_it_lies_below_every_certified_minimum_beyond_round_off():
    """The one rule both wrinkled solvers use to decide that the lowest minimum lies beside a saddle."""
    from solvers.api import SADDLE_LOWER_BY, saddle_below_minima

    assert saddle_below_minima(-1.0, [])  # nothing certified: go on
    assert saddle_below_minima(-1.0 - 1e-9, [-1.0, -0.5])
    assert not saddle_below_minima(-1.0 - 0.5 * SADDLE_LOWER_BY, [-1.0])  # a tie at round-off
    assert not saddle_below_minima(-0.9, [-1.0, -0.5])  # the lowest minimum is lower
