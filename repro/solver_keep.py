"""Folders where a solver keeps, across runs, what a later solve of the same code may reuse (issue 20).

The convention (``keep_variable``): solver ``s`` may keep such things in the folder named by the
environment variable ``RIBBON_REPRO_KEEP_<S>`` (fem does: the ε chain's converged minima,
``solvers.fem.KEEP_VARIABLE``, ``solvers.fem.wrinkled.eps_chain`` "Across processes"; the others keep
nothing).  On the archived tiers (``job_process.ARCHIVED_TIERS``: computed once, over several sittings)
``run`` sets it, for every solver of the run, to ``<results>/<tier>/keep/<solver>-<solver_version>/``:
one folder per version of the solver's code, so that no code reuses the intermediate states of another
(the solver creates it when it first keeps something); git ignores it, as it does ``solutions/``.  Off
those tiers nothing is set, so the ci tier's rows never depend on a folder.

Processes started while the variable is set inherit it (the local executor's workers).  The workers of a
Dask cluster started before the run do not: they solve without the folder — the same numbers, recomputed.
"""

from __future__ import annotations

import os
from contextlib import contextmanager
from pathlib import Path
from typing import Iterable, Iterator

from repro.job_process import ARCHIVED_TIERS
from repro.versions import solver_version

__all__ = ["keep_variable", "keep_folders"]


def keep_variable(solver: str) -> str:
    """The environment variable naming ``solver``'s keep folder: ``RIBBON_REPRO_KEEP_<SOLVER>``."""
    return f"RIBBON_REPRO_KEEP_{solver.upper()}"


@contextmanager
def keep_folders(root: Path, tier: str, solvers: Iterable[str]) -> Iterator[dict[str, Path]]:
    """Within the block, each solver's ``keep_variable`` names ``root/keep/<solver>-<version>`` on the
    archived tiers (nothing elsewhere); the environment is restored afterwards.  Yields the folders."""
    folders: dict[str, Path] = {}
    if tier in ARCHIVED_TIERS:
        folders = {keep_variable(s): Path(root) / "keep" / f"{s}-{solver_version(s)}"
                   for s in dict.fromkeys(solvers)}
    before = {v: os.environ.get(v) for v in folders}
    os.environ.update({v: str(p) for v, p in folders.items()})
    try:
        yield dict(folders)
    finally:
        for v, old in before.items():
            if old is None:
                os.environ.pop(v, None)
            else:
                os.environ[v] = old
