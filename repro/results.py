"""Results on disk: one observation row per scene × solver × resolution, one claim row per claim × solver.

Layout of a results folder (one per tier, ``results/<tier>``): ``observations.csv``, ``claims.csv``,
``work_precision.csv``, ``extremes.csv``, ``profiles/<row key>.npz``, ``fields/<row key>.npz`` (each
solution's fields on its own mesh, ``put_field``), ``solutions/<solve key>.sol`` (what each solve
produced, ``put_solution``; ``repro.archive``) and ``.lock``.

Guarantees (what each one rests on):

- **A kill never leaves a half-written file.**  Every file is written atomically (temporary file in the
  same folder, fsync, ``os.replace``); readers see the old file or the whole new one.
- **A damaged table is never read as data.**  Each table ends with ``# sha256=<digest of the lines
  above>``; a truncated or hand-edited table raises ``ResultsCorrupt`` naming the file.  A damaged
  profile archive raises ``ResultsCorrupt`` too (never a ``BadZipFile``).
- **Concurrent writers lose no row.**  ``put`` and ``upsert`` run under an exclusive ``flock`` on
  ``<root>/.lock``, re-read the table from disk inside the lock and merge into it before the atomic
  replace; any number of processes may write into one folder.  Readers need no lock; ``get`` and the
  table readers re-read a table whenever its checksum line changed (so they see other processes' rows).
- **Every row says its tier.**  A ``Store`` belongs to one tier (``Store(root, tier)``, or inferred from the
  folder name ``results/<tier>``); every row written is stamped with a ``tier`` column, a row of another
  tier is refused on write and a table holding one is refused on read (``TierMismatch``, naming the file
  and both tiers: e.g. ci tables copied into ``results/standard``).  Rows record their ``code_version``
  (observations always; claims, work–precision and extremes once their writers add it) and
  ``check_provenance`` lists, in words, every row whose tier or code version is not the current one.
  An observation row without a tier (the format before tiers) gets the tier its key names
  (``key_tier``), stored by the next write; one whose key names another tier is refused.
- **A profile is what its row recorded.**  ``put`` records the SHA-256 of the row's profiles file;
  ``profile_problem`` names a deleted or damaged one, ``profiles`` raises ``ResultsCorrupt`` saying so, and
  ``reusable`` (what a run reuses) is None for that row, so the run recomputes it.
- **Only the store's own tables** (``observations``, ``claims``, ``work_precision``, ``extremes``) are read
  and checked; any other ``*.csv`` in the folder is not the store's.
- **A wait for the lock is never silent** (``repro.archive.FolderLock``: holder's pid, host, since when),
  and ``check_writable`` deletes the temporary files a killed writer left (``repro.archive.TEMP_GLOBS``).

Observation rows are keyed by solver, scene, resolution and code version (``repro.versions``), so a
rerun reuses finished rows and an interrupted sweep resumes where it stopped; solutions are keyed by the
solver's code alone, so a new version of the observables re-observes them without solving.
"""

from __future__ import annotations

import errno
import math
import os
import re
import shutil
import tempfile
import time
from contextlib import contextmanager
from pathlib import Path
from typing import Any, Callable, Iterable, Iterator, Mapping

import numpy as np
import pandas as pd

from repro.archive import (FolderLock, ResultsCorrupt, ResultsError, arrays_problem, atomic_write_bytes,
                           clean_temporaries, read_arrays, read_solution, read_table, tail_digest,
                           unlink_quietly, write_arrays, write_solution)
from repro.archive import write_table as _write_table

__all__ = ["ResultsError", "ResultsCorrupt", "TierMismatch", "ResultsFolderError", "Store",
           "atomic_write_bytes", "row_key", "TIERS", "CLAIM_KEYS", "EXTREME_KEYS", "WORK_PRECISION_KEYS",
           "SCENE_COLUMNS", "UNDER_RESOLVED"]


#: Tier names (as ``solvers.api.TIERS``; repeated here so that this module imports no solver code).
TIERS: tuple[str, ...] = ("ci", "standard", "paper")
#: The scene's columns of an observation row (``repro.observe_job``).
SCENE_COLUMNS = ("state", "L", "nu", "T", "eps", "loading", "clamp", "n_modes", "seed", "start")
#: Row status of a wrinkled solve whose mesh does not resolve its wavelength (λ/h < rows needed).
UNDER_RESOLVED = "under-resolved"
#: The columns that identify a row of each upserted table.
CLAIM_KEYS: tuple[str, ...] = ("claim", "solver")
EXTREME_KEYS: tuple[str, ...] = ("extreme", "solver")
WORK_PRECISION_KEYS: tuple[str, ...] = ("solver", "state", "observable", "level")
_TABLES = ("observations", "claims", "work_precision", "extremes")
#: What a damaged table costs once it is moved aside (the smallest remedy: that one file).
_REGENERATE = {
    "observations": "the next `python -m repro run` recomputes its rows (re-observing the stored solutions, "
                    "so without solving again where they are intact)",
    "claims": "the next `python -m repro run` re-evaluates the claims from the stored observations",
    "work_precision": "the next `python -m repro bench` recomputes it",
    "extremes": "the next `python -m repro extremes` recomputes it",
}
#: The column of an observation row that records the SHA-256 of its profiles file ("none": no profiles).
PROFILES_DIGEST = "profiles_sha256"
#: A row key's resolution part (``Resolution.key``: ``<tier><±level>``), which says the row's tier.
_KEY_TIER = re.compile(r"^[^-]+-[0-9a-f]{12}-(" + "|".join(TIERS) + r")[+-]\d+-")


class TierMismatch(ResultsError):
    """A row whose tier is not the tier of the results folder it is written to or read from."""


class ResultsFolderError(ResultsError):
    """The results folder is missing, not a folder, or not writable."""


def row_key(solver: str, scene_key: str, resolution_key: str, version: str) -> str:
    return f"{solver}-{scene_key}-{resolution_key}-{version}"


def key_tier(key: Any) -> str | None:
    """The tier an observation row's key names (``<solver>-<scene>-<tier><±level>-<version>``), or None
    (a key of another form, e.g. a fixed triangle budget ``n<count>``)."""
    m = _KEY_TIER.match(str(key))
    return m.group(1) if m else None


def _infer_tier(root: Path, tier: str | None) -> str:
    if tier is not None:
        if tier not in TIERS:
            raise ValueError(f"tier must be one of {TIERS}, got {tier!r}")
        return tier
    if root.name in TIERS:
        return root.name
    raise ValueError(f"cannot tell the tier of results folder {root}: name it results/<tier> "
                     f"(one of {', '.join(TIERS)}) or pass Store(root, tier=...)")


def _is_missing(v: Any) -> bool:
    return v is None or (isinstance(v, float) and math.isnan(v))


def _norm(v: Any) -> Any:
    """A key value in a form that compares equal across CSV round trips (1 == 1.0, np.int64(1) == 1)."""
    if isinstance(v, np.generic):
        v = v.item()
    if isinstance(v, float) and v.is_integer():
        return int(v)
    return v


def _key_tuples(df: pd.DataFrame, keys: Iterable[str]) -> list[tuple]:
    cols = [df[k] if k in df else pd.Series([None] * len(df), index=df.index) for k in keys]
    return [tuple(_norm(v) for v in t) for t in zip(*cols)] if len(df) else []


class Store:
    """The results folder of one tier (see the module docstring for what it guarantees).

    Parameters
    ----------
    root : folder of the tier's tables, e.g. ``results/ci``; created on the first write.
    tier : the tier its rows belong to; default: the folder's name, which must then be a tier name.
    """

    def __init__(self, root: Path | str, tier: str | None = None) -> None:
        self.root = Path(root)
        self.tier = _infer_tier(self.root, tier)
        self.obs_path = self.root / "observations.csv"
        self.claims_path = self.root / "claims.csv"
        self._cache: dict[Path, tuple[str | None, pd.DataFrame]] = {}
        self._index: dict[str, dict[str, Any]] = {}
        self._index_digest: str | None = None
        self._inferred: dict[Path, int] = {}  # per table: rows whose tier was read from their keys
        self._refresh_index()  # a corrupt or mislabelled table is refused when the store is opened

    # -- reading ------------------------------------------------------------------------------------
    def path(self, name: str) -> Path:
        """The file of table ``name`` (``"observations"``, ``"claims"``, ``"extremes"``, …)."""
        return self.root / f"{name}.csv"

    def _load(self, path: Path) -> pd.DataFrame:
        """The table at ``path`` as it is on disk now (re-read only when its checksum line changed)."""
        digest = tail_digest(path)
        cached = self._cache.get(path)
        if cached is not None and cached[0] == digest:
            return cached[1]
        df, digest = read_table(path, _REGENERATE.get(path.stem, "the command that wrote it recomputes it"))
        df = self._infer_row_tiers(path, df)
        self._check_tier_on_read(path, df)
        self._cache[path] = (digest, df)
        return df

    def _infer_row_tiers(self, path: Path, df: pd.DataFrame) -> pd.DataFrame:
        """Observation rows written before tiers were recorded get the tier their key names (in memory;
        the next write of the table stores it: the restamp).  A row whose key names another tier than
        the folder's is then refused by ``_check_tier_on_read``."""
        if df.empty or path != self.obs_path or "key" not in df:
            return df
        missing = df["tier"].isna() if "tier" in df else pd.Series(True, index=df.index)
        if not missing.any():
            return df
        df = df.copy()
        inferred = df.loc[missing, "key"].map(key_tier)
        df["tier"] = (df["tier"] if "tier" in df else pd.Series(np.nan, index=df.index)).astype(object)
        df.loc[missing, "tier"] = inferred.where(inferred.notna(), np.nan)
        self._inferred[path] = int(inferred.notna().sum())
        return df

    def _check_tier_on_read(self, path: Path, df: pd.DataFrame) -> None:
        if df.empty or "tier" not in df:
            return
        tiers = df["tier"].dropna().astype(str)
        foreign = tiers[tiers != self.tier]
        if len(foreign):
            found = ", ".join(f"{t!r} ({n} rows)" for t, n in foreign.value_counts().items())
            how = " (rows without a tier column: their keys name it)" if self._inferred.get(path) else ""
            whole = "it" if len(foreign) == len(df) else f"it (or those {len(foreign)} rows)"
            raise TierMismatch(f"{path} holds rows of tier {found}{how}, but it is in the results folder of "
                               f"tier {self.tier!r}: copied from another tier's folder? Move {whole} back to "
                               f"results/<its tier>/ (or aside); nothing else in the folder need change")

    def _refresh_index(self) -> None:
        df = self._load(self.obs_path)
        digest = self._cache[self.obs_path][0]
        if digest != self._index_digest:
            self._index = {rec["key"]: rec for rec in df.to_dict("records")} if not df.empty else {}
            self._index_digest = digest

    def verify(self) -> list[str]:
        """Read every table of the folder (checksum and tier); return the names of those present.

        Raises ``ResultsCorrupt`` or ``TierMismatch`` on the first table that fails.
        """
        present = []
        for name in _TABLES:  # only the store's own tables: any other *.csv here is not the store's
            if self.path(name).exists():
                self._load(self.path(name))
                present.append(name)
        return present

    # -- writing ------------------------------------------------------------------------------------
    @contextmanager
    def _lock(self) -> Iterator[None]:
        """Exclusive lock of the folder for one read–merge–write (not reentrant: never nest it); a wait
        for it says on stderr who holds it and for how long (``repro.archive.FolderLock``)."""
        self.root.mkdir(parents=True, exist_ok=True)
        with FolderLock(self.root / ".lock"):
            yield

    def _stamp_row(self, path: Path, row: Mapping[str, Any]) -> dict[str, Any]:
        row = dict(row)
        if _is_missing(row.get("tier")):
            row["tier"] = self.tier
        elif str(row["tier"]) != self.tier:
            raise TierMismatch(f"refusing to write a row of tier {row['tier']!r} into {path}, the results "
                               f"folder of tier {self.tier!r}")
        return row

    def _stamp_frame(self, path: Path, df: pd.DataFrame) -> pd.DataFrame:
        df = df.copy()
        if "tier" not in df:
            df["tier"] = self.tier
        df["tier"] = df["tier"].astype(object).where(df["tier"].notna(), self.tier)
        bad = df["tier"].astype(str) != self.tier
        if bad.any():
            found = ", ".join(sorted(set(df.loc[bad, "tier"].astype(str))))
            raise TierMismatch(f"refusing to write {int(bad.sum())} rows of tier {found} into {path}, the "
                               f"results folder of tier {self.tier!r}")
        return df

    def _replace(self, path: Path, df: pd.DataFrame) -> None:
        """Write ``df`` as the table at ``path`` (caller holds the lock) and remember it as read."""
        digest = _write_table(path, df)
        self._cache[path] = (digest, df)

    def check_writable(self) -> None:
        """Raise ``ResultsFolderError`` (one line naming the folder and what to do) unless rows can be
        written here: the folder exists or can be made, is a folder, and accepts a file."""
        for p in [self.root, *self.root.parents]:
            if p.exists() and not p.is_dir():
                raise ResultsFolderError(f"{p} is a file, not a folder: pass --results a folder "
                                         f"(results are stored in <results>/{self.tier}/)")
            if p.exists():
                break
        try:
            self.root.mkdir(parents=True, exist_ok=True)
            self.clean_temporaries()
            with self._lock():
                fd, probe = tempfile.mkstemp(dir=self.root, prefix=".probe.")
                os.close(fd)
                os.unlink(probe)
        except OSError as exc:
            if exc.errno in (errno.ENOSPC, errno.EDQUOT):
                raise
            raise ResultsFolderError(f"cannot write into results folder {self.root}: {exc.strerror or exc}; "
                                     f"make it writable or pass --results a folder you can write") from exc

    def clean_temporaries(self, before: float | None = None) -> list[Path]:
        """Delete the temporary files a killed writer left in the folder and its sub-folders (ours only:
        ``repro.archive.TEMP_GLOBS``, older than ``before`` (default: now) and held by no live writer)."""
        subs = [self.root / d for d in ("profiles", "fields", "solutions")]
        subs += sorted(p for p in (self.root / "keep").glob("*") if p.is_dir())  # repro.solver_keep
        return clean_temporaries([self.root, *subs], time.time() if before is None else before)

    def free_bytes(self) -> int:
        """Free space on the results folder's file system (of its nearest existing parent)."""
        p = self.root
        while not p.exists() and p != p.parent:
            p = p.parent
        return shutil.disk_usage(p).free

    # -- observations -------------------------------------------------------------------------------
    def get(self, key: str) -> dict[str, Any] | None:
        """The observation row ``key`` (written by this process or any other), or None."""
        self._refresh_index()
        return self._index.get(key)

    def put(self, row: dict[str, Any], profiles: dict[str, np.ndarray] | None = None) -> None:
        """Store one finished observation: its profiles first, then the row, merged under the folder's
        lock into the table as it is on disk (so rows other processes wrote meanwhile are kept)."""
        row = self._stamp_row(self.obs_path, row)
        key = row["key"]
        row[PROFILES_DIGEST] = (write_arrays(self._profile_path(key), profiles) if profiles else "none")
        with self._lock():
            self._refresh_index()
            self._index[key] = row
            self._replace(self.obs_path, pd.DataFrame(list(self._index.values())))
            self._index_digest = self._cache[self.obs_path][0]

    def _profile_path(self, key: str) -> Path:
        return self.root / "profiles" / f"{key}.npz"

    def profile_problem(self, key: str) -> str | None:
        """Why the profiles of row ``key`` cannot be read (deleted, damaged, not the file its row
        records: ``repro.archive.arrays_problem``), or None when they can or the row has none."""
        row = self.get(key)
        if row is None:
            return None
        return arrays_problem(self._profile_path(key), row.get(PROFILES_DIGEST), str(row.get("status")))

    def reusable(self, key: str) -> dict[str, Any] | None:
        """The observation row ``key`` if a run may reuse it as it is: stored, with its profiles intact;
        None otherwise (the run then recomputes the row and its profiles)."""
        row = self.get(key)
        return row if row is not None and self.profile_problem(key) is None else None

    def profiles(self, key: str) -> dict[str, np.ndarray]:
        """The profiles stored with row ``key`` ({} if none); ``ResultsCorrupt`` (saying why, and that a
        rerun recomputes them) if the row has profiles that are missing or damaged."""
        remedy = (f"rerun `python -m repro run --tier {self.tier}` (or the `bench`/`branches` that made this "
                  f"row): it recomputes this row's profiles")
        why = self.profile_problem(key)
        if why is not None:
            raise ResultsCorrupt(f"{why}; {remedy}")
        return read_arrays(self._profile_path(key), remedy)

    def put_field(self, key: str, arrays: Mapping[str, np.ndarray]) -> None:
        """Store the field of observation ``key`` (``fields/<key>.npz``: its mesh and nodal / per-triangle
        arrays, see ``repro.execute.solution_fields``), written atomically; call it before ``put``."""
        write_arrays(self.root / "fields" / f"{key}.npz", arrays)

    def field(self, key: str) -> dict[str, np.ndarray]:
        """The field stored with row ``key`` ({} if none: a row stored before fields were kept, a failed
        solve, a solution without a mesh); ``ResultsCorrupt`` if the archive is damaged."""
        return read_arrays(self.root / "fields" / f"{key}.npz",
                           f"move this one file aside (export then lists its row as missing); "
                           f"Store.discard({key!r}) makes the next run recompute that row with its field")

    # -- solutions ----------------------------------------------------------------------------------
    def put_solution(self, solve_key: str, packed: bytes) -> None:
        """Keep what a solve produced (``solutions/<solve key>.sol``: ``repro.archive.pack_solution``),
        keyed by the solver's code only, so that an edit of the observables re-observes it instead of
        re-solving."""
        write_solution(self.root / "solutions" / f"{solve_key}.sol", packed)

    def solution(self, solve_key: str) -> Any | None:
        """The stored solution ``solve_key``, or None (none stored, or damaged: solve again)."""
        return read_solution(self.root / "solutions" / f"{solve_key}.sol")

    def discard(self, key: str) -> None:
        """Forget observation ``key`` (its row, its profiles and its field), e.g. after a damaged field:
        the next run recomputes them."""
        with self._lock():
            self._refresh_index()
            if self._index.pop(key, None) is not None:
                self._replace(self.obs_path, pd.DataFrame(list(self._index.values())))
                self._index_digest = self._cache[self.obs_path][0]
            unlink_quietly(str(self._profile_path(key)))
            unlink_quietly(str(self.root / "fields" / f"{key}.npz"))

    def observations(self, latest: bool = True) -> pd.DataFrame:
        """The observation table; with ``latest``, only the newest row per solver × scene × resolution
        (rows of older code versions stay on disk for provenance but are not mixed into figures)."""
        self._refresh_index()
        df = self._load(self.obs_path).copy()
        if latest and not df.empty:
            cols = [c for c in ("solver", "state", "L", "nu", "T", "eps", "loading", "clamp", "n_modes",
                                "seed", "start", "tier", "level") if c in df]
            df = df.drop_duplicates(subset=cols, keep="last")
        return df

    # -- the other tables ---------------------------------------------------------------------------
    def upsert(self, name: str, df: pd.DataFrame, keys: Iterable[str],
               keep_old: Callable[[dict[str, Any], dict[str, Any]], bool] | None = None) -> pd.DataFrame:
        """Merge ``df`` into table ``name``: under the lock, rows of the table on disk with the same
        ``keys`` are replaced, the others kept; every row is stamped with the store's tier.  Returns the
        merged table.  ``keep_old(old, new)``: True keeps the stored row ``old`` instead of ``new`` of the
        same keys (decided under the lock; e.g. a timeout never replaces a stored result)."""
        keys = tuple(keys)
        path = self.path(name)
        missing = [k for k in keys if k not in df]
        if missing and not df.empty:
            raise ValueError(f"rows for {path} lack the key columns {missing}")
        if df.empty:
            return self.table(name)
        df = self._stamp_frame(path, df)
        with self._lock():
            old = self._load(path)
            if keep_old is not None and not old.empty:
                stored = dict(zip(_key_tuples(old, keys), old.to_dict("records")))
                drop = [keep_old(stored[t], r) if t in stored else False
                        for t, r in zip(_key_tuples(df, keys), df.to_dict("records"))]
                df = df[[not d for d in drop]]
                if df.empty:
                    return old.copy()
            if not old.empty:
                new = set(_key_tuples(df, keys))
                keep = [t not in new for t in _key_tuples(old, keys)]
                if any(keep):
                    df = pd.concat([old[keep], df], ignore_index=True)
            self._replace(path, df)
        return df.copy()

    def write_claims(self, df: pd.DataFrame) -> None:
        """Merge claim rows into ``claims.csv``, keyed by (claim, solver): other rows are kept."""
        self.upsert("claims", df, CLAIM_KEYS)

    def claims(self) -> pd.DataFrame:
        return self.table("claims")

    def write_table(self, name: str, df: pd.DataFrame) -> None:
        """Replace table ``name`` as a whole (prefer ``upsert``: this drops rows other writers added)."""
        df = self._stamp_frame(self.path(name), df)
        with self._lock():
            self._replace(self.path(name), df)

    def table(self, name: str) -> pd.DataFrame:
        return self._load(self.path(name)).copy()

    # -- provenance ---------------------------------------------------------------------------------
    def check_provenance(self, expected_versions: Mapping[str, str] | None = None) -> list[str]:
        """Warnings, one sentence each, for stored rows that do not say they are of this tier and of
        the current code (``expected_versions``: solver name → ``code_version(solver)``).

        Rows of another tier raise ``TierMismatch`` (they are refused, not warned about).  Observations
        are judged by their latest row per scene (what the report shows); older rows are history.
        """
        out: list[str] = []
        for name in _TABLES:
            df = self.observations() if name == "observations" else self.table(name)
            if df.empty:
                continue
            out += self._tier_warnings(name, df) + self._version_warnings(name, df, expected_versions or {})
        return out

    def _tier_warnings(self, name: str, df: pd.DataFrame) -> list[str]:
        n = len(df) if "tier" not in df else int(df["tier"].isna().sum())
        if not n:
            return []
        if name == "observations":  # their keys name no tier (else it was read from them)
            return [f"{self.path(name)}: {n} rows record no tier and their keys name none (written before "
                    f"tiers were recorded, on a fixed triangle budget); they are read as tier "
                    f"{self.tier!r} — if they are not of it, move the file back to results/<its tier>/"]
        return [f"{self.path(name)}: {n} rows record no tier (written before tiers were recorded); "
                f"they are read as tier {self.tier!r} — {self._rerun_hint(name)}: it replaces them with "
                f"rows that record it"]

    def _version_warnings(self, name: str, df: pd.DataFrame, expected: Mapping[str, str]) -> list[str]:
        if not expected or "solver" not in df:
            return []
        out = []
        for solver, current in expected.items():
            rows = df[df["solver"].astype(str) == solver]
            if rows.empty:
                continue
            hint = self._rerun_hint(name, solver)
            if "code_version" not in rows:
                out.append(f"{self.path(name)}: {len(rows)} {solver} rows record no code version (written "
                           f"before versions were recorded) — {hint} to recompute them with code {current}")
                continue
            vers = rows["code_version"].astype(object).where(rows["code_version"].notna(), "none")
            for v, n in vers.astype(str)[vers.astype(str) != current].value_counts().items():
                out.append(f"{self.path(name)}: {n} {solver} rows computed by code version {v}, not the "
                           f"current {current} — {hint} to recompute them")
        return out

    def _rerun_hint(self, name: str, solver: str | None = None) -> str:
        cmd = {"observations": "run", "claims": "run", "work_precision": "bench",
               "extremes": "extremes"}.get(name, "all")
        return (f"rerun `python -m repro {cmd} --tier {self.tier}"
                + (f" --solver {solver}" if solver else "") + "`")
