"""The committed results store of the standard tier (``results/standard/``): its manifest and its audit.

The standard tier's solves take hours of two cores, so they are computed once per code version, committed,
and checked (issue 20), the way reference data are published:

- ``write_manifest(folder)``: ``ARCHIVE.json`` beside the tables — per table (``*.csv``) its SHA-256, its
  rows, and per solver the code versions that computed its rows with the date each was first archived;
  the profiles (``profiles/*.npz``) and the solvers' kept packs (``kept/*.tar.xz``,
  ``repro.kept_points``) each as a count and one SHA-256 over their names and digests; the command
  that computes the store.  ``run --tier standard`` rewrites it at the end of every sitting (an
  interrupted one too), so a partial store is committed sealed.  The raw fields and the stored
  solutions are not archived (``.gitignore``).
- ``audit(folder)``: every table read back against its own checksum line and tier (``results.Store``)
  and against the manifest; a table, profile or pack changed since it was archived, a table missing from it,
  a row of another tier are *failures*.  Rows whose code version is not the current one are *stale* and
  claims not in the archive *pending*: neither fails.  Then the cheapest archived wrinkled row per
  solver (``cheapest_rows``) is solved again and compared with its stored row (``resolve_and_compare``:
  U to 1e-9 relative, λ and A to 1e-6) where its code version is the current one; an irreproducible
  row fails, a stale one is reported as stale.
- ``python -m repro audit [--results DIR]``: the audit of ``DIR/standard`` (exit 3 on a failure).
"""

from __future__ import annotations

import datetime as _dt
import hashlib
import json
import math
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

from repro import execute
from repro.archive import atomic_write_bytes
from repro.kept_points import KEPT_DIR
from repro.claims import select
from repro.plan import Job
from repro.results import SCENE_COLUMNS, UNDER_RESOLVED, ResultsError, Store
from repro.versions import code_versions
from solvers.api import Resolution, Scene

__all__ = ["MANIFEST", "COMMAND", "TOLERANCES", "MAX_MB", "ResolveResult", "AuditReport", "write_manifest",
           "read_manifest", "audit", "cheapest_rows", "resolve_and_compare", "expected_claim_rows"]

#: The manifest's file name, in the archived folder.
MANIFEST = "ARCHIVE.json"
#: What computes (and resumes) the archive.
COMMAND = "python -m repro run --tier standard"
#: Relative tolerance of each observable that ``resolve_and_compare`` compares (where stored finite):
#: the energy to 1e-9, the wavelength and amplitude to 1e-6 (issue 20); a buckling row's ε_c as λ.
TOLERANCES: dict[str, float] = {"U": 1e-9, "wrinkle_wavelength": 1e-6, "wrinkle_amplitude": 1e-6,
                                "eps_c": 1e-6}


#: The most the committed store may hold (issue 20), in MB: ``audit`` says when it is over.
MAX_MB = 50


#: The committed folders of files beside the tables: (folder, glob, manifest key).  ``kept``: the solvers'
#: kept intermediates (``repro.kept_points``).
_FILE_SETS = (("profiles", "*.npz", "profiles"), (KEPT_DIR, "*.tar.xz", "kept"))


def _archived_files(folder: Path) -> list[Path]:
    """The files of ``folder`` that are committed: its tables, manifest, profiles and kept packs."""
    extra = [f for sub, pattern, _ in _FILE_SETS if (folder / sub).is_dir()
             for f in sorted((folder / sub).glob(pattern))]
    return sorted(folder.glob("*.csv")) + sorted(folder.glob(MANIFEST)) + extra


def _sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _files_digest(folder: Path, sub: str = "profiles", pattern: str = "*.npz") -> tuple[int, str]:
    """(number of files ``sub/pattern``, SHA-256 over their names and SHA-256s)."""
    h = hashlib.sha256()
    files = sorted((folder / sub).glob(pattern)) if (folder / sub).is_dir() else []
    for f in files:
        h.update(f"{f.name} {_sha256(f)}\n".encode())
    return len(files), h.hexdigest()


def read_manifest(folder: Path | str) -> dict[str, Any] | None:
    """The manifest of ``folder`` (None when there is none); ``ResultsError`` when it is not JSON."""
    path = Path(folder) / MANIFEST
    if not path.is_file():
        return None
    try:
        return json.loads(path.read_text())
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise ResultsError(f"{path} is not a valid manifest ({exc}): restore it from git") from exc


def _now() -> str:
    return _dt.datetime.now(_dt.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")


def write_manifest(folder: Path | str, command: str = COMMAND) -> dict[str, Any]:
    """Seal ``folder``: write ``ARCHIVE.json`` for the tables and profiles as they are now (the date a
    code version was first archived is kept from the previous manifest).  Returns the manifest."""
    folder = Path(folder)
    store = Store(folder)
    old = read_manifest(folder) or {}
    now = _now()
    tables: dict[str, Any] = {}
    for name in store.verify():  # each table read back against its checksum line and tier first
        df = store.observations(latest=False) if name == "observations" else store.table(name)
        before = old.get("tables", {}).get(f"{name}.csv", {}).get("code_versions", {})
        versions: dict[str, dict[str, Any]] = {}
        if {"solver", "code_version"} <= set(df.columns):
            for (solver, ver), g in df.groupby(["solver", df["code_version"].astype(str)]):
                first = before.get(str(solver), {}).get(ver, {}).get("archived", now)
                versions.setdefault(str(solver), {})[ver] = {"rows": int(len(g)), "archived": first}
        tables[f"{name}.csv"] = {"sha256": _sha256(store.path(name)), "rows": int(len(df)),
                                 "code_versions": versions}
    manifest: dict[str, Any] = {"tier": store.tier, "command": command, "sealed": now, "tables": tables}
    for sub, pattern, key in _FILE_SETS:
        n, digest = _files_digest(folder, sub, pattern)
        if n or key == "profiles":  # no "kept" entry for a store without packs (as sealed before them)
            manifest[key] = {"files": n, "sha256": digest}
    atomic_write_bytes(folder / MANIFEST, (json.dumps(manifest, indent=1, sort_keys=True) + "\n").encode())
    return manifest


def expected_claim_rows() -> list[tuple[str, str]]:
    """Every (claim, solver) row a complete run writes (``run.select`` of everything)."""
    return [(c.id, s) for c, s in select(None)]


@dataclass
class ResolveResult:
    """One archived row solved again: ``status`` "reproduced", "irreproducible" or "stale" (its code
    version is not the current one, so it was not solved)."""

    key: str
    solver: str
    status: str
    detail: str
    wall_time: float = math.nan

    @property
    def failed(self) -> bool:
        return self.status == "irreproducible"


@dataclass
class AuditReport:
    """What ``audit`` found: the archived tables, failures (a corrupt or irreproducible row fails the
    audit), stale rows and pending claims (which do not), and the re-solves."""

    folder: Path
    tables: dict[str, dict[str, Any]] = field(default_factory=dict)
    failures: list[str] = field(default_factory=list)
    stale: list[str] = field(default_factory=list)
    pending: list[tuple[str, str]] = field(default_factory=list)
    resolved: list[ResolveResult] = field(default_factory=list)
    size: int = 0

    @property
    def ok(self) -> bool:
        return not self.failures and not any(r.failed for r in self.resolved)

    def lines(self) -> list[str]:
        """The report in words, one line each."""
        out = [f"archive {self.folder}: {len(self.tables)} tables, {self.size / 1e6:.1f} MB committed"
               + (f" — over the {MAX_MB} MB the archive may hold" if self.size > MAX_MB * 1e6 else "")]
        for name, t in self.tables.items():
            vers = "; ".join(f"{s} {v} ({d['rows']} rows, {d['archived']})"
                             for s, vs in t.get("code_versions", {}).items() for v, d in vs.items())
            out.append(f"  {name}: {t['rows']} rows, sha256 {t['sha256'][:12]}…"
                       + (f"; {vers}" if vers else ""))
        n_all = len(expected_claim_rows())
        if not self.tables:
            out.append(f"archive empty: all {n_all} claim rows pending; computed by `{COMMAND}`")
        elif self.pending:
            out.append(f"{len(self.pending)} of {n_all} claim rows pending (not archived yet; `{COMMAND}`)")
        out += [f"stale: {s}" for s in self.stale]
        out += [f"re-solve {r.solver} {r.key}: {r.status} — {r.detail}" for r in self.resolved]
        out += [f"FAILED: {f}" for f in self.failures]
        out += [f"FAILED: re-solve of {r.key} is irreproducible: {r.detail}"
                for r in self.resolved if r.failed]
        out.append("audit: " + ("ok" if self.ok else "FAILED"))
        return out


def _check_against_manifest(folder: Path, store: Store, manifest: Mapping[str, Any] | None,
                            rep: AuditReport) -> None:
    present = store.verify()  # raises on a table that fails its own checksum or holds another tier's rows
    if manifest is None:
        if present:
            rep.failures.append(f"{folder} holds {', '.join(present)} but no {MANIFEST}: an unsealed store; "
                                f"`{COMMAND}` seals it at the end of each sitting")
        return
    if manifest.get("tier") != store.tier:
        rep.failures.append(f"{folder / MANIFEST} is of tier {manifest.get('tier')!r}, not {store.tier!r}")
    listed = dict(manifest.get("tables", {}))
    for name in present:
        entry = listed.pop(f"{name}.csv", None)
        if entry is None:
            rep.failures.append(f"{store.path(name)} is not in {MANIFEST} (written after the archive was "
                                f"sealed?): rerun `{COMMAND}` to recompute and seal it")
            continue
        rep.tables[f"{name}.csv"] = entry
        if _sha256(store.path(name)) != entry.get("sha256"):
            rep.failures.append(f"{store.path(name)} does not match its SHA-256 in {MANIFEST}: changed after "
                                f"it was archived; restore it from git, or recompute it with `{COMMAND}`")
    for name in listed:
        rep.failures.append(f"{folder / name} is listed in {MANIFEST} but missing: restore it from git")
    for sub, pattern, key in _FILE_SETS:
        n, digest = _files_digest(folder, sub, pattern)
        sealed = manifest.get(key, {})
        if (n, digest) != (sealed.get("files", 0), sealed.get("sha256", hashlib.sha256().hexdigest())):
            rep.failures.append(f"{folder / sub}: {n} files that do not match {MANIFEST} "
                                f"({sealed.get('files', 0)} archived): a file changed or is missing")


def audit(folder: Path | str, resolve: bool = True, quiet: bool = True,
          states: tuple[str, ...] = ("wrinkled",)) -> AuditReport:
    """Checksums and provenance of every archived table of ``folder``, the pending claims, and (with
    ``resolve``) the re-solve of the cheapest archived row per solver of each of ``states`` (default: the
    wrinkled state, ``cheapest_rows``)."""
    folder = Path(folder)
    rep = AuditReport(folder)
    if not folder.is_dir():
        rep.pending = expected_claim_rows()
        return rep
    try:
        store = Store(folder)
        _check_against_manifest(folder, store, read_manifest(folder), rep)
    except ResultsError as exc:  # a table that fails its own checksum, another tier's rows, a bad manifest
        rep.failures.append(str(exc))
        return rep
    rep.stale = store.check_provenance(code_versions())
    claims = store.claims()
    have = set(zip(claims.claim, claims.solver)) if not claims.empty else set()
    rep.pending = [k for k in expected_claim_rows() if k not in have]
    rep.size = sum(f.stat().st_size for f in _archived_files(folder))
    if resolve and not rep.failures:
        for state in states:
            for row in cheapest_rows(folder, state, code_versions()).values():
                rep.resolved.append(resolve_and_compare(row, quiet=quiet))
    return rep


def cheapest_rows(folder: Path | str, state: str = "wrinkled",
                  current: Mapping[str, str] | None = None) -> dict[str, dict[str, Any]]:
    """Per solver, the archived row of ``state`` (default start, converged) that is the least work to
    solve again from scratch: the coarsest ladder level, then the largest ε (nearest threshold, and on
    the fine tiers the shortest ε chain), then the smallest mesh, then the least wall time.  The stored
    wall time alone understates a solve whose chain minima were kept by an earlier one (fem on the
    archived tiers: the ε sweep's first row took 91 s and solved the chain, the next ones 57–326 s with
    its points kept, while the audit, with no keep folder, solves the whole chain: 176 s for the first).
    Within a level ε goes before the mesh: the T̃ and L̃ sweeps sit at ε = 3.7e-9, and a −2 row there
    solves its own chain from 4e-8 (fem, T̃ = 0.005: 276 s under load against 74–91 s for the ε sweep's
    −2 row at 1.5e-8), so the L̃ = 4 sheet's half-size mesh, with as long a chain, is the likely dearer
    pick (an estimate: that row is not archived yet).  Among the rows of
    the ``current`` code version (solver → version) where the solver has any, so that a stale row is
    picked only when every row is stale."""
    obs = Store(folder).observations(latest=False)  # every version's rows: the current one preferred
    if obs.empty or "state" not in obs:
        return {}
    sel = obs[(obs.state == state) & obs.status.isin(["ok", UNDER_RESOLVED]) & obs.converged.astype(bool)]
    if "start" in sel:
        sel = sel[sel.start == "default"]
    out = {}
    for solver, g in sel.groupby("solver"):
        now = g[g.code_version.astype(str) == (current or {}).get(str(solver))] if "code_version" in g else g
        pick = now if not now.empty else g
        order = [c for c in ("level", "eps", "n_triangles", "wall_time") if c in pick]
        out[str(solver)] = pick.sort_values(order, ascending=[c != "eps" for c in order]).iloc[0].to_dict()
    return out


def _job_of(row: Mapping[str, Any]) -> Any:
    """The job that computed an observation row (its solver, scene columns, tier and level)."""
    ints = {"n_modes", "seed"}
    strs = {"state", "loading", "clamp", "start"}
    kw = {k: (int(row[k]) if k in ints else str(row[k]) if k in strs else float(row[k]))
          for k in SCENE_COLUMNS if k in row}
    return Job(str(row["solver"]), Scene(**kw), Resolution(str(row["tier"]), int(row["level"])))


def _close(stored: float, new: float, rtol: float) -> bool:
    if math.isnan(stored):
        return math.isnan(new)
    return math.isfinite(new) and abs(new - stored) <= rtol * max(abs(stored), 1e-300)


def resolve_and_compare(row: Mapping[str, Any], quiet: bool = True) -> ResolveResult:
    """Solve the job of an archived observation ``row`` again and compare the new row with it: the
    status, and each observable of ``TOLERANCES`` stored finite, to its relative tolerance.  A row whose
    code version is not the current one is not solved (status "stale": the archive is out of date, not
    wrong); one whose key is not its job's is irreproducible (a row edited or moved)."""
    solver, key = str(row["solver"]), str(row["key"])
    current = code_versions([solver])[solver]
    stored_version = str(row.get("code_version"))
    if stored_version != current:
        return ResolveResult(key, solver, "stale", f"computed by code version {stored_version}, the current "
                             f"is {current}: not solved (rerun `{COMMAND}` to recompute it)")
    job = _job_of(row)
    if job.key(current) != key:
        return ResolveResult(key, solver, "irreproducible", f"the row's scene columns give key "
                             f"{job.key(current)}, not its key {key}: edited?")
    if not quiet:
        print(f"audit: solving {job.label()} again", file=sys.stderr, flush=True)
    t0 = time.perf_counter()
    new, _ = execute.solve_and_observe(job)
    wall = time.perf_counter() - t0
    diffs = []
    if new.get("status") != row.get("status"):
        diffs.append(f"status {new.get('status')!r} (stored {row.get('status')!r}: {new.get('message', '')})")
    for name, rtol in TOLERANCES.items():
        if name not in row:
            continue
        a, b = float(row[name]), float(new.get(name, math.nan))
        if not _close(a, b, rtol):
            rel = abs(b - a) / abs(a) if a and math.isfinite(a) and math.isfinite(b) else math.inf
            diffs.append(f"{name} = {b!r}, stored {a!r} (relative difference {rel:.2g} > {rtol:g})")
    compared = [n for n in TOLERANCES if n in row]
    if diffs:
        return ResolveResult(key, solver, "irreproducible", "; ".join(diffs), wall)
    return ResolveResult(key, solver, "reproduced", f"{', '.join(compared)} within "
                         + ", ".join(f"{TOLERANCES[n]:g}" for n in compared) + f" ({wall:.1f} s)", wall)
