"""Code versions: which sources a stored result depends on, as short hashes.

- ``solver_version(solver)``: the solver's package and the shared interface (``solvers/api.py``,
  ``solvers/__init__.py``) — keys a stored solution (``Store.put_solution``);
- ``observables_version()``: ``repro/observables/`` and ``repro/states.py`` — what turns a solution into
  observations;
- ``code_version(solver)``: both — keys an observation row.

So editing one solver keeps the other solvers' rows; editing an observable changes every row's
``code_version`` but no ``solver_version``: the stored solutions are re-observed, nothing is re-solved.
"""

from __future__ import annotations

import hashlib
from pathlib import Path
from typing import Iterable

from solvers import SOLVER_NAMES

__all__ = ["solver_version", "observables_version", "code_version", "code_versions"]

_ROOT = Path(__file__).resolve().parent.parent


def _digest(files: Iterable[Path]) -> str:
    h = hashlib.sha1()
    for f in files:
        h.update(f.relative_to(_ROOT).as_posix().encode())
        h.update(f.read_bytes())
    return h.hexdigest()[:10]


def solver_version(solver: str | None = None) -> str:
    """Hash of the solver's package (every solver's if None) and of the shared interface."""
    pkg = _ROOT / "solvers" / solver if solver else _ROOT / "solvers"
    shared = {_ROOT / "solvers" / "api.py", _ROOT / "solvers" / "__init__.py"}
    return _digest(sorted(set(pkg.rglob("*.py")) | shared))


def observables_version() -> str:
    """Hash of the observables' sources (``repro/observables/``, and ``repro/states.py``, which says which
    function observes which state and which fields are stored)."""
    return _digest(sorted((_ROOT / "repro" / "observables").glob("*.py")) + [_ROOT / "repro" / "states.py"])


def code_version(solver: str | None = None) -> str:
    """Hash of everything that determines an observation row: ``solver_version`` and
    ``observables_version``."""
    return hashlib.sha1(f"{solver_version(solver)}+{observables_version()}".encode()).hexdigest()[:10]


def code_versions(solvers: Iterable[str] = SOLVER_NAMES) -> dict[str, str]:
    """``code_version`` per solver (every solver's by default), computed once per run so that rows and
    lookups use the same one.  The one place that maps solvers to their versions: a test that pins the
    versions patches ``repro.versions.code_version`` (or ``solver_version``/``observables_version``),
    which this reads at call time."""
    return {s: code_version(s) for s in solvers}
