"""Two independent solvers behind one interface (``solvers.api``).

``get_solver(name)`` for each of ``SOLVER_NAMES`` returns an object with ``solve(scene, resolution)``;
``unavailable`` says why a solver cannot run here ("" if it can: e.g. the external ``evolver``).
Each solver is a package whose states are modules: ``solvers/<name>/<state>.py`` defines
``solve(scene, resolution) -> Solution``; adding a state is adding such a module and naming it in the
package's ``STATE_MODULES``.  The two solvers never import each other.
"""

from __future__ import annotations

import dataclasses
import importlib
import os
import time

#: Thread limits of the native libraries under the sparse factorizations, set unless the user set them
#: (before CHOLMOD and its GNU OpenMP runtime load: the runtime reads it at load).
#: NOTE: measured (benchmarks/bench_omp_threads.py, RESULTS_wrinkled_fem.md §12): Debian's CHOLMOD starts
#: a team of OpenMP threads at its first factorization even with OMP_NUM_THREADS=1 (only
#: OMP_THREAD_LIMIT caps it), and on 2 cores they only spin: a fem wrinkled ci 0 solve took 194 s wall
#: (339 s CPU) by default, 128 s (222 s) with OMP_THREAD_LIMIT=1 — the same 411 steps and the same U to
#: the last digit.  OpenBLAS's own threads are left alone: one thread (123 s) changes the summation order,
#: and with it the last digits of every row (and a φ² of the tension field by 1.3e-6: a flat direction).
NATIVE_THREADS = {"OMP_THREAD_LIMIT": "1"}
for _name, _value in NATIVE_THREADS.items():
    os.environ.setdefault(_name, _value)

from solvers.api import NotSupported, Resolution, Scene, Solution  # noqa: E402 — after the thread counts

__all__ = ["SOLVER_NAMES", "NATIVE_THREADS", "get_solver", "StateDispatchSolver"]

SOLVER_NAMES = ("fem", "dmesh", "evolver")


class StateDispatchSolver:
    """Dispatch ``solve`` to ``<package>.<STATE_MODULES[state]>.solve``; record wall time."""

    def __init__(self, name: str, package: str, state_modules: dict[str, str], small_strain: bool = True,
                 ladder_shift: dict[str, int] | None = None, unavailable: str = "") -> None:
        self.name = name
        self.small_strain = small_strain
        self.ladder_shift = dict(ladder_shift or {})
        self.unavailable = unavailable
        self._package = package
        # a solver that cannot run here (an external binary missing, or not opted in) implements nothing
        self._state_modules = {} if unavailable else dict(state_modules)
        self.states = tuple(self._state_modules)

    def solve(self, scene: Scene, resolution: Resolution) -> Solution:
        if scene.state not in self._state_modules:
            raise NotSupported(f"solver {self.name!r} does not implement state {scene.state!r}")
        module = importlib.import_module(f"{self._package}.{self._state_modules[scene.state]}")
        t0 = time.perf_counter()
        sol = module.solve(scene, resolution)
        if not sol.meta.wall_time:
            meta = dataclasses.replace(sol.meta, wall_time=time.perf_counter() - t0)
            sol = dataclasses.replace(sol, meta=meta)
        return sol

    def release_caches(self) -> None:
        """Drop what the solver keeps between solves for reuse (the package's ``release_caches()``, if it
        has one): called by the harness after the last job of a run of one solver and state."""
        hook = getattr(importlib.import_module(self._package), "release_caches", None)
        if hook is not None:
            hook()

    def __repr__(self) -> str:
        return f"<solver {self.name}: {', '.join(self.states)}>"


def get_solver(name: str) -> StateDispatchSolver:
    """The solver called ``name`` (one of ``SOLVER_NAMES``)."""
    if name not in SOLVER_NAMES:
        raise ValueError(f"solver must be one of {SOLVER_NAMES}, got {name!r}")
    pkg = importlib.import_module(f"solvers.{name}")
    unavailable = pkg.unavailable() if hasattr(pkg, "unavailable") else ""
    return StateDispatchSolver(name, f"solvers.{name}", pkg.STATE_MODULES, getattr(pkg, "SMALL_STRAIN", True),
                               getattr(pkg, "LADDER_SHIFT", None), unavailable)
