"""Command line: ``python -m repro list | run | report``.

    python -m repro list [-k EXPR]                 the claims (and which solvers can run them)
    python -m repro run [--tier ci] [-k EXPR] [--solver fem] [--jobs 2] [--report]
    python -m repro report [--tier ci]             Markdown + HTML from the stored results
    python -m repro extremes [--tier ci]           the stiff / extreme scenes, bounded in time
    python -m repro bench [--tier ci]              error against run time (work–precision)
    python -m repro all [--tier ci]                run + bench + extremes + report (the main job)

``-k`` selects claim × solver pairs named ``<solver>-<claim id>`` the way ``pytest -k`` does.
"""

from __future__ import annotations

import argparse
import sys

import pandas as pd
from pathlib import Path

from solvers import SOLVER_NAMES, get_solver
from solvers.api import TIERS

__all__ = ["main"]


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="python -m repro", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = p.add_subparsers(dest="cmd", required=True)
    for name in ("list", "run", "report", "extremes", "bench", "all"):
        q = sub.add_parser(name)
        q.add_argument("-k", dest="expr", default=None, help="pytest-style selection, e.g. 'threshold and fem'")
        q.add_argument("--tier", default="ci", choices=tuple(TIERS), help="resolution tier (default: ci)")
        q.add_argument("--results", default="results", help="results folder (default: ./results)")
        q.add_argument("--solver", action="append", choices=SOLVER_NAMES, help="restrict to a solver (repeatable)")
        if name in ("run", "all"):
            q.add_argument("--jobs", type=int, default=1, help="worker processes (default 1)")
            q.add_argument("--report", action="store_true", help="write the report afterwards")
            q.add_argument("--quiet", action="store_true", help="no progress lines")
        if name in ("extremes", "all"):
            q.add_argument("--timeout", type=float, default=60.0, help="seconds per scene and solver (default 60)")
        if name in ("run", "report", "all"):
            q.add_argument("--out", default=None, help="report folder (default: ./report/<tier>)")
    return p


def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    solvers = tuple(args.solver or SOLVER_NAMES)
    from repro.kexpr import KExprError
    from repro.run import select

    try:
        pairs = select(args.expr, solvers=solvers)
    except KExprError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    if args.cmd == "list":
        states = {s: get_solver(s).states for s in solvers}
        for c in dict.fromkeys(c for c, _ in pairs):
            ok = [s for s in solvers if (c, s) in pairs and set(c.needs) <= set(states[s])]
            print(f"{c.id:42s} {c.source:28s} {'runnable: ' + ','.join(ok) if ok else 'not runnable yet: needs ' + ','.join(c.needs)}")
        return 0
    from repro.report import build_report
    from repro.results import ResultsCorrupt, Store
    from repro.run import results_dir, run

    try:
        if args.cmd == "all":
            args.report = True
            df = run(args.expr, args.tier, solvers, args.results, args.jobs, args.quiet)
            print(df[["claim", "solver", "verdict", "value", "uncertainty", "wall_time"]].to_string(index=False))
        if args.cmd in ("bench", "all"):
            from repro.workprecision import work_precision

            store = Store(results_dir(args.tier, args.results))
            df = work_precision(store, args.tier, solvers, quiet=getattr(args, "quiet", False))
            store.write_table("work_precision", df)
            print(df.to_string(index=False, max_rows=40))
            if args.cmd == "bench":
                return 0
        if args.cmd in ("extremes", "all"):
            from repro.extremes import run_extremes

            store = Store(results_dir(args.tier, args.results))
            df = run_extremes(args.tier, solvers, args.timeout, args.expr if args.cmd == "extremes" else None)
            if df.empty:
                print("error: -k selected no extreme scene", file=sys.stderr)
                return 2
            old = store.table("extremes")
            if not old.empty:  # a selection (-k) replaces its own rows and keeps the others
                keep = ~old.set_index(["extreme", "solver"]).index.isin(df.set_index(["extreme", "solver"]).index)
                df = pd.concat([old[keep], df], ignore_index=True)
            store.write_table("extremes", df)
            print(df[["extreme", "solver", "outcome", "wall_time", "detail"]].to_string(index=False, max_colwidth=70))
            if args.cmd == "extremes":
                return 0
        if args.cmd == "run":
            if not pairs:
                print("error: -k selected no claim", file=sys.stderr)
                return 2
            df = run(args.expr, args.tier, solvers, args.results, args.jobs, args.quiet)
            print(df[["claim", "solver", "verdict", "value", "uncertainty", "wall_time"]].to_string(index=False))
            if not args.report:
                return 0
        out = Path(args.out or Path("report") / args.tier)
        md, html_path = build_report(Store(results_dir(args.tier, args.results)), out, args.tier)
        print(f"report written: {md} and {html_path}")
    except ResultsCorrupt as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 3
    return 0
