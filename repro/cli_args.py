"""The command line's arguments (``parser``): every command's options and the checks of their values
(``--timeout``, ``--jobs``); argparse's errors on one line with exit code 2.  Used by ``repro.cli``."""

from __future__ import annotations

import argparse
import math
from typing import NoReturn

from solvers import SOLVER_NAMES
from solvers.api import TIERS

__all__ = ["parser", "EXIT_USAGE"]

#: Exit code of a usage error (``repro.cli`` lists them all).
EXIT_USAGE = 2


class _Parser(argparse.ArgumentParser):
    """argparse, with its errors on one line (argparse prints the whole usage block first)."""

    def error(self, message: str) -> NoReturn:
        self.exit(EXIT_USAGE, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def _timeout(text: str) -> float | None:
    """``--timeout``: seconds > 0 (finite), or ``none`` for no limit."""
    if text.strip().lower() == "none":
        return None
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not (math.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"must be a number of seconds > 0 (finite), or 'none' for no limit; "
                                         f"got {text!r}")
    return value


def _jobs(text: str) -> int:
    """``--jobs``: an integer ≥ 1."""
    try:
        value = int(text)
    except ValueError:
        value = 0
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be an integer ≥ 1 (worker processes); got {text!r}")
    return value


#: The commands that take ``--jobs``, and what it means for each beyond "worker processes".
_JOBS_HELP = {"run": "; with --executor dask: LocalCluster workers",
              "all": "; with --executor dask: LocalCluster workers",
              "extremes": "; extremes: scenes solved at once, each in its child", "branches": ""}

_K_HELP = {"list": "<solver>-<claim id>", "run": "<solver>-<claim id>", "extremes": "<solver>-<extreme id>",
           "bench": "<solver>-<state>", "export": "<solver>-<state> (e.g. fem-planar, dmesh-tension_field)"}


_K_EXAMPLE = {"export": "tension_field and not dmesh"}
_EXPORT_HELP = """Write every selected stored solution's fields as one <row key>.vtu per row (extra 'export':
meshio), and index.csv naming each file's solver, state, scene and level; open them in ParaView.
Point data u_x, u_y, zeta, displacement (for Warp By Vector), mode_<k> (buckling); cell data
sigma_xx, sigma_yy, sigma_xy, zone (tension field: 0 slack, 1 wrinkled, 2 taut).  Rows are named
<solver>-<state> for -k; the latest row per scene and resolution is exported.

examples:
  python -m repro export                                  every stored row of the ci tier
  python -m repro export -k fem-tension_field --level 0   fem's tension-field solves on ci level 0
  python -m repro export -k "planar and not dmesh" --out /tmp/planar
"""


def parser(description: str) -> argparse.ArgumentParser:
    """The parser of ``python -m repro``, its help opening with ``description``."""
    p = _Parser(prog="python -m repro", description=description,
                formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = p.add_subparsers(dest="cmd", required=True)
    for name in ("list", "run", "report", "extremes", "bench", "branches", "all", "export"):
        q = (sub.add_parser(name, description=_EXPORT_HELP,
                            formatter_class=argparse.RawDescriptionHelpFormatter)
             if name == "export" else sub.add_parser(name))
        # report and all take -k/--solver only to refuse them with a message (see _check_selection)
        q.add_argument("-k", dest="exprs", action="append", default=None, metavar="EXPR",
                       help=(f"pytest-style selection on {_K_HELP[name]}, e.g. "
                             f"{_K_EXAMPLE.get(name, 'threshold and fem')!r}; repeated: combined with 'and'")
                       if name in _K_HELP else argparse.SUPPRESS)
        q.add_argument("--solver", action="append", choices=SOLVER_NAMES,
                       help="restrict to a solver (repeatable)" if name != "report" else argparse.SUPPRESS)
        if name != "list":
            q.add_argument("--tier", default="ci", choices=tuple(TIERS), help="resolution tier (default: ci)")
            q.add_argument("--results", default="results",
                           help="results folder; the tier's tables are in <results>/<tier>/ "
                                "(default: ./results; a folder named after the tier is taken as that "
                                "tier's folder itself: --results results/ci is results/ci, "
                                "not results/ci/ci)")
        if name in _JOBS_HELP:
            q.add_argument("--jobs", type=_jobs, default=1,
                           help=f"worker processes, ≥ 1 (default 1){_JOBS_HELP[name]}")
        if name in ("run", "all"):
            q.add_argument("--executor", default="local", choices=("local", "dask"),
                           help="where the solves run: local (this machine, --jobs processes; default) "
                                "or dask (extra 'distributed'; a LocalCluster of --jobs workers, "
                                "or --scheduler), e.g. --executor dask --jobs 4")
            q.add_argument("--scheduler", default=None, metavar="ADDRESS",
                           help="with --executor dask: a running scheduler (tcp://host:8786, or a scheduler "
                                "file *.json, e.g. from dask-jobqueue on SLURM) instead of a LocalCluster")
        if name == "export":
            q.add_argument("--level", type=int, action="append", default=None,
                           help="only rows of this refinement level (repeatable; default: all levels)")
            q.add_argument("--format", default="vtu", choices=("vtu",), help="file format (default: vtu)")
            q.add_argument("--out", default=None,
                           help="folder of the files, one <row key>.vtu per row, and index.csv "
                                "(default: ./fields/<tier>)")
        if name == "run":
            q.add_argument("--report", action="store_true", help="write the report afterwards")
        if name in ("run", "bench", "extremes", "branches", "all"):
            q.add_argument("--quiet", action="store_true", help="no progress lines")
        if name in ("extremes", "all"):
            q.add_argument("--timeout", type=_timeout, default=60.0, metavar="SECONDS",
                           help="seconds per scene and solver, > 0, or 'none' for no limit (default 60)")
        if name in ("run", "report", "all"):
            q.add_argument("--out", default=None, help="report folder (default: ./report/<tier>)")
    c = sub.add_parser("costs", help="the cost table (tier × state × solver) of a stored run (repro.costs)")
    c.add_argument("--tier", default="ci", choices=tuple(TIERS), help="resolution tier (default: ci)")
    c.add_argument("--results", default="results",
                   help="results folder that holds <tier>/ (default: ./results)")
    c.add_argument("--readme", default=None, metavar="FILE",
                   help="rewrite FILE's block between <!-- costs:begin --> and <!-- costs:end -->")
    c.add_argument("--label", default=None,
                   help="provenance line under the table (default: the store, its code versions and today)")
    a = sub.add_parser("audit", help="audit the archived standard-tier store (repro.archive_audit)")
    a.add_argument("--results", default="results",
                   help="the folder that holds standard/ (default: ./results, the committed archive)")
    a.add_argument("--no-resolve", action="store_true",
                   help="checksums and provenance only: do not solve the cheapest wrinkled rows again")
    a.add_argument("--seal", action="store_true",
                   help="rewrite standard/ARCHIVE.json for the tables as they are (after recomputing them)")
    return p
