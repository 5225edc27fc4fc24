"""Command line: ``python -m repro list | run | report | extremes | bench | branches | all | export | audit``.

    python -m repro list [-k EXPR] [--solver S]              the claims (and which solvers can run them)
    python -m repro run [--tier ci] [-k EXPR] [--solver S] [--jobs 2] [--report]
                        [--executor local|dask] [--scheduler ADDRESS]
    python -m repro report [--tier ci]                       Markdown + HTML from the stored results
    python -m repro extremes [--tier ci] [-k EXPR] [--solver S] [--timeout 60|none]
    python -m repro bench [--tier ci] [-k EXPR] [--solver S]  error against run time (work–precision)
    python -m repro branches [--tier ci] [--solver S]        the wrinkled state's branch study
    python -m repro all [--tier ci] [--solver S]             run + bench + extremes + branches + report
                                                             (the main job)
    python -m repro export [--tier ci] [-k EXPR] [--solver S] [--level N] [--format vtu] [--out DIR]
                                                             stored fields as .vtu files, for ParaView
    python -m repro audit [--results DIR] [--no-resolve] [--seal]
                                                             the committed standard-tier store: checksums,
                                                             provenance, a re-solve per solver (exit 3 on
                                                             a corrupt or irreproducible row)

``--executor dask`` runs the solves of ``run``/``all`` on Dask (extra ``distributed``): a LocalCluster of
``--jobs`` workers, or the cluster whose scheduler is at ``--scheduler`` (``tcp://host:8786`` or a
scheduler file ``*.json``, e.g. from dask-jobqueue's SLURMCluster).  Rows are stored by this process as
each solve finishes, as with the local executor; the workers must run the same checkout.

``-k`` selects the way ``pytest -k`` does, on names ``<solver>-<claim id>`` (list, run),
``<solver>-<extreme id>`` (extremes) or ``<solver>-<state>`` (bench, export: ``fem-planar``,
``dmesh-tension_field``).  A repeated ``-k`` is combined:
``-k a -k b`` means ``(a) and (b)``.  ``report`` renders every stored result and ``all`` runs every
part, so they take no ``-k`` (``all`` honours ``--solver``).  ``bench`` and ``extremes`` merge their rows
into their tables: rows of other solvers and scenes are kept.

Exit codes:
    0    done
    1    an internal error (a traceback: please report it)
    2    usage error: an option out of its range, a malformed or empty -k selection, an option the
         command does not take, an optional extra the command needs is not installed
    3    results or output folder problem: missing (report), nothing stored (report, export), a file
         (--results or --out), not writable, named after another tier, a table that fails its checksum
         or holds rows of another tier
    4    disk full while writing (finished rows are kept: free space and rerun)
    5    executor problem: the Dask scheduler unreachable or lost, workers on other code (finished rows
         are kept: rerun to resume)
    130  interrupted (Ctrl-C): finished rows are kept, rerun to resume
    143  terminated (SIGTERM): the same
"""

from __future__ import annotations

import argparse
import errno
import signal
import sys
import threading
import time
from pathlib import Path
from typing import Any, Sequence

from repro.cli_args import EXIT_USAGE, parser
from solvers import SOLVER_NAMES, get_solver

__all__ = ["main", "EXIT_USAGE", "EXIT_RESULTS", "EXIT_DISK_FULL", "EXIT_INTERRUPTED", "EXIT_TERMINATED",
           "EXIT_EXECUTOR"]

EXIT_RESULTS, EXIT_DISK_FULL, EXIT_INTERRUPTED, EXIT_TERMINATED = 3, 4, 130, 143
EXIT_EXECUTOR = 5
#: Refuse to start a command that writes when its file system has less free space than this.
MIN_FREE_BYTES = 1 << 20


class UsageError(Exception):
    """A command line that cannot do what it says (exit code 2)."""


def _parser() -> argparse.ArgumentParser:
    return parser(__doc__)


# -- checks before the first solve ------------------------------------------------------------------
def _expr(args: argparse.Namespace) -> str | None:
    """The -k expressions as one (``(a) and (b)``), checked for syntax."""
    from repro.kexpr import KExprError, matches

    exprs = args.exprs or []
    expr = exprs[0] if len(exprs) == 1 else " and ".join(f"({e})" for e in exprs) if exprs else None
    if expr is not None:
        try:
            matches(expr, "")
        except KExprError as exc:
            raise UsageError(f"-k: {exc}") from exc
    return expr


def _check_selection(args: argparse.Namespace) -> None:
    if args.cmd == "report" and (args.exprs or args.solver):
        raise UsageError("report renders every stored result and takes no -k/--solver; select what to "
                         "(re)compute with `run -k ...`, then run `report`")
    if getattr(args, "scheduler", None) and args.executor != "dask":
        raise UsageError("--scheduler ADDRESS needs --executor dask")
    if args.cmd == "branches" and args.exprs:
        raise UsageError("branches runs the whole study (every ε of the tier's wrinkled ε sweep); "
                         "restrict it with --solver")
    if args.cmd == "all" and args.exprs:
        raise UsageError("all runs every part (claims, bench, extremes) and takes no -k; use -k with "
                         "`run`, `bench` or `extremes`, then `report`")


def _resolve_results(args: argparse.Namespace) -> None:
    """``--results`` names the folder that holds ``<tier>/``; one that is itself the tier's folder
    (``--results results/ci`` with ``--tier ci``, and no ``results/ci/ci`` there) is used as it is, never
    nested into ``results/ci/ci``.  One named after another tier is refused (``ResultsFolderError``)."""
    from repro.results import TIERS as STORE_TIERS
    from repro.results import ResultsFolderError

    if not hasattr(args, "results"):
        return
    base = Path(args.results)
    if (base / args.tier).is_dir() or base.name not in STORE_TIERS:
        return  # the usual layout: <results>/<tier>/
    if base.name == args.tier:
        args.results = str(base.parent)  # <results>/<tier> is this very folder
        return
    raise ResultsFolderError(f"--results {base} is the folder of tier {base.name!r} (its name), but --tier "
                             f"is {args.tier!r}: pass --results {base.parent} (the folder that holds "
                             f"<tier>/) with --tier {args.tier}, or --tier {base.name}")


def _check_out(args: argparse.Namespace) -> None:
    """``--out`` names a folder (made if missing): refused before any work when it, or a folder above it,
    is an existing file (``ResultsFolderError``, exit 3)."""
    from repro.results import ResultsFolderError

    if not getattr(args, "out", None):
        return
    out = Path(args.out)
    for p in [out, *out.parents]:
        if p.exists():
            if not p.is_dir():
                what = "is a file" if p == out else f"is inside {p}, a file"
                raise ResultsFolderError(f"--out {out} {what}, not a folder: pass --out a folder (it is made "
                                         f"if missing; its files are replaced)")
            return


def _open_store(args: argparse.Namespace, write: bool) -> Any:
    """The tier's Store, checked: a folder (made if missing when ``write``), writable when ``write``,
    with room to write, every table matching its checksum and its tier."""
    from repro.results import ResultsFolderError, Store

    base = Path(args.results)
    if base.exists() and not base.is_dir():
        raise ResultsFolderError(f"--results {base} is a file, not a folder: pass the folder that holds "
                                 f"<tier>/ (default ./results)")
    root = base / args.tier
    if not write and not root.is_dir():
        raise ResultsFolderError(f"no results folder {root}: "
                                 f"run `python -m repro run --tier {args.tier}` first, "
                                 f"or pass --results the folder that holds {args.tier}/")
    store = Store(root, tier=args.tier)
    if write:
        store.check_writable()
        if store.free_bytes() < MIN_FREE_BYTES:
            raise OSError(errno.ENOSPC, f"less than {MIN_FREE_BYTES >> 20} MiB free", str(root))
    store.verify()
    if write:
        _note_accelerators(args)  # once, before the first solve: what this machine goes without
    return store


def _note_accelerators(args: argparse.Namespace) -> None:
    """Say once per command which optional accelerators are missing, what that costs (measured) and
    what installs them (``repro.accelerators``); silent when none is missing."""
    from repro.accelerators import start_note

    if getattr(args, "_accelerators_noted", False):
        return
    args._accelerators_noted = True
    if note := start_note(figures=args.cmd == "all" or bool(getattr(args, "report", False))):
        print(note, file=sys.stderr, flush=True)


#: Commands that solve: their closing line gives the time and the peak resident memory.
_SOLVING = ("run", "all", "bench", "extremes", "branches")


def _closing_line(cmd: str, seconds: float) -> str:
    """``<cmd> done in … s; peak resident memory … GB`` (``getrusage``'s ``ru_maxrss`` of this process,
    and of the largest child process that has exited: pool workers, the extremes' children)."""
    try:
        import resource
    except ImportError:  # not on this platform
        return f"{cmd} done in {seconds:.0f} s"
    scale = 1 if sys.platform == "darwin" else 1024  # ru_maxrss is bytes on macOS, KiB on Linux
    own = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * scale / 1e9
    kids = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss * scale / 1e9
    return (f"{cmd} done in {seconds:.0f} s; peak resident memory {own:.2f} GB"
            + (f" (largest child process {kids:.2f} GB)" if kids > 0 else ""))


# -- the commands -----------------------------------------------------------------------------------
def _list(expr: str | None, solvers: tuple[str, ...]) -> int:
    from repro.run import select

    pairs = select(expr, solvers=solvers)
    if not pairs:
        raise UsageError(f"-k {expr!r} selected no claim (see `python -m repro list`)")
    states = {s: get_solver(s).states for s in solvers}
    for c in dict.fromkeys(c for c, _ in pairs):
        ok = [s for s in solvers if (c, s) in pairs and set(c.needs) <= set(states[s])]
        print(f"{c.id:42s} {c.source:28s} "
              f"{'runnable: ' + ','.join(ok) if ok else 'not runnable yet: needs ' + ','.join(c.needs)}")
    return 0


def _run_claims(args: argparse.Namespace, expr: str | None, solvers: tuple[str, ...]) -> None:
    from repro.run import run, select

    if not select(expr, solvers=solvers):
        raise UsageError(f"-k {expr!r} selected no claim (see `python -m repro list`)")
    from repro.executors import make_executor

    executor = make_executor(args.executor, args.jobs, args.scheduler)  # refused before the first solve
    _open_store(args, write=True)
    try:
        # the default executor is not passed: run() makes it, as it always has
        kw = {"executor": executor} if args.executor != "local" else {}
        df = run(expr, args.tier, solvers, args.results, args.jobs, args.quiet, **kw)
    finally:
        executor.close()
    print(df[["claim", "solver", "verdict", "value", "uncertainty", "wall_time"]].to_string(index=False))


def _bench(args: argparse.Namespace, expr: str | None, solvers: tuple[str, ...]) -> None:
    from repro.results import WORK_PRECISION_KEYS
    from repro.workprecision import series, work_precision

    if not series(solvers, expr):
        raise UsageError(f"-k {expr!r} selected no work–precision series (names: <solver>-<state>)")
    store = _open_store(args, write=True)
    df = work_precision(store, args.tier, solvers, quiet=args.quiet, only=expr)
    store.upsert("work_precision", df, WORK_PRECISION_KEYS)  # other solvers' and states' rows are kept
    print(df.to_string(index=False, max_rows=40) if not df.empty else "no series had three finite levels")


def _extremes(args: argparse.Namespace, expr: str | None, solvers: tuple[str, ...]) -> None:
    from repro.extremes import run_extremes, select_extremes

    if not select_extremes(solvers, expr):
        raise UsageError(f"-k {expr!r} selected no extreme scene (names: <solver>-<extreme id>)")
    store = _open_store(args, write=True)
    # each row is merged into extremes.csv as it finishes (an interrupted run keeps them)
    df = run_extremes(args.tier, solvers, args.timeout, expr, store=store, quiet=args.quiet, jobs=args.jobs)
    print(df[["extreme", "solver", "outcome", "wall_time", "detail"]].to_string(index=False, max_colwidth=70))


def _branches(args: argparse.Namespace, solvers: tuple[str, ...]) -> None:
    from repro.run import solve_branch_study
    from repro.studies import branch_rows, branch_summary

    store = _open_store(args, write=True)
    solve_branch_study(store, args.tier, solvers, args.jobs, quiet=args.quiet)
    obs = store.observations()
    summary, n = branch_summary(obs, args.tier, solvers), len(branch_rows(obs, args.tier, solvers))
    print(summary.to_string(index=False) if not summary.empty
          else f"{n} branch-study rows; no summary (a default path or the finer level is missing)")


def _report(args: argparse.Namespace) -> None:
    from repro.report import build_report
    from repro.results import ResultsFolderError
    from repro.versions import code_versions

    store = _open_store(args, write=False)
    if store.claims().empty and store.observations().empty:
        raise ResultsFolderError(f"nothing stored in {store.root}: "
                                 f"run `python -m repro run --tier {args.tier}` first")
    for w in store.check_provenance(code_versions(SOLVER_NAMES)):
        print(f"warning: {w}", file=sys.stderr)
    out = Path(args.out or Path("report") / args.tier)
    md, html_path = build_report(store, out, args.tier)
    print(f"report written: {md} and {html_path}")


def _export(args: argparse.Namespace, expr: str | None, solvers: tuple[str, ...]) -> int:
    from repro.export import _meshio, export_fields, row_name, select_rows
    from repro.results import ResultsFolderError

    _meshio()  # the missing extra is refused before anything is read
    store = _open_store(args, write=False)
    if select_rows(store, expr, solvers, args.level).empty:
        stored = select_rows(store)
        if stored.empty:
            raise ResultsFolderError(f"nothing stored in {store.root}: run `python -m repro run --tier "
                                     f"{args.tier}` first (export writes the fields its solves keep)")
        names = ", ".join(f"{n} ({c})" for n, c in stored.apply(row_name, axis=1).value_counts().items())
        sel = " ".join([f"-k {expr!r}"] * bool(expr) + [f"--solver {s}" for s in args.solver or []]
                       + [f"--level {lv}" for lv in args.level or []])
        raise UsageError(f"{sel} selected no stored row (names: <solver>-<state>; stored: {names})")
    out = Path(args.out or Path("fields") / args.tier)
    rep = export_fields(store, out, expr, solvers, args.level, args.format)
    for key, why in rep.missing:
        print(f"missing field: {key}: {why}", file=sys.stderr)
    if not rep.written:
        raise ResultsFolderError(f"none of the {len(rep.missing)} selected rows has a stored field "
                                 f"(see above); fields are kept by solves of this version on: rerun them")
    print(f"{len(rep.written)} files written to {out} (index: {rep.index})"
          + (f"; {len(rep.missing)} rows without a field (listed above)" if rep.missing else ""))
    return 0


def _audit(args: argparse.Namespace) -> int:
    """``audit``: the archive's report in words; 3 (``EXIT_RESULTS``) on a corrupt or irreproducible row
    (stale rows and pending claims do not fail)."""
    from repro import archive_audit

    base = Path(args.results)
    folder = base if base.name == "standard" and not (base / "standard").is_dir() else base / "standard"
    if args.seal:
        archive_audit.write_manifest(folder)
    rep = archive_audit.audit(folder, resolve=not args.no_resolve, quiet=False)
    print("\n".join(rep.lines()))
    return 0 if rep.ok else EXIT_RESULTS


def _seal_standard(args: argparse.Namespace) -> None:
    """Rewrite the standard store's ``ARCHIVE.json`` (``archive_audit.write_manifest``) after a command
    that wrote into it, so that the store can be committed as it is."""
    from repro.archive_audit import write_manifest

    write_manifest(Path(args.results) / args.tier)


def _costs(args: argparse.Namespace) -> int:
    """Print (and with --readme, write into the README) the cost table of ``<results>/<tier>``."""
    import datetime

    from repro.costs import cost_markdown, cost_table, update_readme
    from repro.results import ResultsFolderError, Store

    root = Path(args.results) / args.tier
    if not (root / "observations.csv").is_file():
        raise ResultsFolderError(f"nothing stored in {root}: run `python -m repro all --tier {args.tier} "
                                 f"--results {args.results}` first")
    store = Store(root, tier=args.tier)
    obs = store.observations()
    extremes = store.table("extremes") if (root / "extremes.csv").is_file() else None
    versions = ", ".join(f"{s} {v}" for s, v in sorted(obs.groupby("solver")["code_version"].first().items()))
    label = args.label or (f"Generated by `python -m repro costs` from `{root}` on "
                           f"{datetime.date.today().isoformat()} (code versions: {versions}).")
    block = cost_markdown(cost_table(obs, extremes), label=label)
    print(block)
    if args.readme:
        changed = update_readme(args.readme, block)
        print(f"{args.readme}: {'updated' if changed else 'unchanged'}", file=sys.stderr)
    return 0


def _dispatch(args: argparse.Namespace) -> int:
    if args.cmd == "audit":  # takes none of the other commands' options
        return _audit(args)
    if args.cmd == "costs":
        _resolve_results(args)
        return _costs(args)
    _check_selection(args)
    _resolve_results(args)
    _check_out(args)
    expr = _expr(args)
    solvers = tuple(dict.fromkeys(args.solver or SOLVER_NAMES))
    if args.cmd == "list":
        return _list(expr, solvers)
    if args.cmd == "export":
        return _export(args, expr, solvers)
    if args.cmd in ("run", "all"):
        _run_claims(args, expr, solvers)
    if args.cmd in ("bench", "all"):
        _bench(args, expr, solvers)
    if args.cmd in ("extremes", "all"):
        _extremes(args, expr, solvers)
    if args.cmd in ("branches", "all"):
        _branches(args, solvers)
    if args.tier == "standard" and args.cmd in ("bench", "extremes", "branches", "all"):
        _seal_standard(args)  # the committed archive's manifest covers what they wrote (run seals itself)
    if args.cmd == "report" or args.cmd == "all" or getattr(args, "report", False):
        _report(args)
    return 0


def _oserror(exc: OSError) -> int:
    """One line for an OSError of the user's file system, with its exit code."""
    where = exc.filename or "the results folder"
    if exc.errno in (errno.ENOSPC, errno.EDQUOT):
        print(f"error: no space left on the device writing {where} ({exc.strerror}): free some space and "
              f"rerun; finished rows are kept", file=sys.stderr)
        return EXIT_DISK_FULL
    print(f"error: cannot write {where}: {exc.strerror or exc}; make it writable, or pass --results/--out "
          f"a folder you can write", file=sys.stderr)
    return EXIT_RESULTS


def main(argv: Sequence[str] | None = None) -> int:
    """Run one command; return its exit code (see the module docstring)."""
    from repro.executors import ExecutorError, MissingExtra
    from repro.export import ExportError
    from repro.results import ResultsError

    try:
        args = _parser().parse_args(argv)
    except SystemExit as exc:  # argparse: --help (0) or a usage error (2)
        return int(exc.code or 0)
    previous = _on_sigterm()
    t0 = time.perf_counter()
    try:
        rc = _dispatch(args)
        if rc == 0 and args.cmd in _SOLVING:
            print(_closing_line(args.cmd, time.perf_counter() - t0), file=sys.stderr)
        return rc
    except _Terminated:
        print("terminated; finished rows are kept, rerun to resume", file=sys.stderr)
        return EXIT_TERMINATED
    except KeyboardInterrupt:
        print("interrupted; finished rows are kept, rerun to resume", file=sys.stderr)
        return EXIT_INTERRUPTED
    except UsageError as exc:
        print(f"python -m repro {args.cmd}: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except (MissingExtra, ExportError) as exc:
        print(f"python -m repro {args.cmd}: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except ExecutorError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_EXECUTOR
    except ResultsError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_RESULTS
    except OSError as exc:
        if exc.errno in (errno.ENOSPC, errno.EDQUOT, errno.EACCES, errno.EPERM, errno.EROFS, errno.EEXIST,
                         errno.ENOTDIR, errno.EISDIR):
            return _oserror(exc)
        raise
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)


class _Terminated(KeyboardInterrupt):
    """SIGTERM, raised like Ctrl-C so that the same clean-up runs (children killed, rows kept)."""


def _on_sigterm() -> Any:
    """Turn SIGTERM into ``_Terminated`` for this call of ``main``; return the handler it replaced."""
    if threading.current_thread() is not threading.main_thread():
        return None

    def handler(signum: int, frame: Any) -> None:
        raise _Terminated

    return signal.signal(signal.SIGTERM, handler)
