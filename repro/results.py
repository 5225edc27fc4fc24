"""Results on disk: one observation row per scene × solver × resolution, one claim row per claim × solver.

Layout of a results folder (one per tier): ``observations.csv``, ``claims.csv``,
``profiles/<row key>.npz``.  Every file is written atomically (temporary file, fsync, ``os.replace``),
and each table ends with a line ``# sha256=<digest of the lines above>``: a truncated or hand-edited
table is detected (``ResultsCorrupt``) and never read as data.  Rows are keyed by solver, scene, resolution and code
version, so a rerun reuses finished rows and an interrupted sweep resumes where it stopped.
"""

from __future__ import annotations

import hashlib
import io
import os
import tempfile
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

__all__ = ["ResultsCorrupt", "Store", "code_version", "atomic_write_bytes", "row_key"]

_ROOT = Path(__file__).resolve().parent.parent


class ResultsCorrupt(RuntimeError):
    """A results file does not match its checksum (truncated, or edited by hand)."""


def code_version(solver: str | None = None) -> str:
    """Hash of the sources that determine an observation: the solver's package (all solvers if None),
    the shared interface, and the observables — so editing one solver keeps the other's rows valid."""
    h = hashlib.sha1()
    pkg = _ROOT / "solvers" / solver if solver else _ROOT / "solvers"
    shared = [_ROOT / "solvers" / "api.py", _ROOT / "solvers" / "__init__.py"] if solver else []
    files = sorted(set(pkg.rglob("*.py")) | set(shared)) + [_ROOT / "repro" / "observables.py"]
    for f in files:
        h.update(f.relative_to(_ROOT).as_posix().encode())
        h.update(f.read_bytes())
    return h.hexdigest()[:10]


def row_key(solver: str, scene_key: str, resolution_key: str, version: str) -> str:
    return f"{solver}-{scene_key}-{resolution_key}-{version}"


def atomic_write_bytes(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` so that readers see either the old file or the whole new one."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


_TRAILER = b"# sha256="


def _write_table(path: Path, df: pd.DataFrame) -> None:
    # NOTE: the checksum travels inside the same file, so one atomic replace covers data and checksum
    # together: a kill at any instant leaves either the old table or the new one, both verifiable.
    data = df.to_csv(index=False).encode()
    atomic_write_bytes(path, data + _TRAILER + hashlib.sha256(data).hexdigest().encode() + b"\n")


def _read_table(path: Path) -> pd.DataFrame:
    if not path.exists():
        return pd.DataFrame()
    raw = path.read_bytes()
    head, sep, digest = raw.rpartition(_TRAILER)
    if not sep or digest.strip().decode(errors="replace") != hashlib.sha256(head).hexdigest():
        raise ResultsCorrupt(f"{path} does not match its checksum line: truncated or edited; "
                             f"move it aside (or delete the folder) to recompute")
    if not head.strip():
        return pd.DataFrame()
    return pd.read_csv(io.BytesIO(head))


class Store:
    """The results folder of one tier."""

    def __init__(self, root: Path | str) -> None:
        self.root = Path(root)
        self.obs_path = self.root / "observations.csv"
        self.claims_path = self.root / "claims.csv"
        self._obs = _read_table(self.obs_path)
        self._index: dict[str, dict[str, Any]] = {}
        if not self._obs.empty:
            for rec in self._obs.to_dict("records"):
                self._index[rec["key"]] = rec

    # -- observations -------------------------------------------------------------------------------
    def get(self, key: str) -> dict[str, Any] | None:
        return self._index.get(key)

    def put(self, row: dict[str, Any], profiles: dict[str, np.ndarray] | None = None) -> None:
        """Store one finished observation: its profiles first, then the row (both atomically)."""
        key = row["key"]
        if profiles:
            buf = io.BytesIO()
            np.savez_compressed(buf, **{k: np.asarray(v) for k, v in profiles.items()})
            atomic_write_bytes(self.root / "profiles" / f"{key}.npz", buf.getvalue())
        self._index[key] = dict(row)
        self._obs = pd.DataFrame(list(self._index.values()))
        _write_table(self.obs_path, self._obs)

    def profiles(self, key: str) -> dict[str, np.ndarray]:
        path = self.root / "profiles" / f"{key}.npz"
        if not path.exists():
            return {}
        with np.load(path) as z:
            return {k: z[k] for k in z.files}

    def observations(self, latest: bool = True) -> pd.DataFrame:
        """The observation table; with ``latest``, only the newest row per solver × scene × resolution
        (rows of older code versions stay on disk for provenance but are not mixed into figures)."""
        df = self._obs.copy()
        if latest and not df.empty:
            cols = [c for c in ("solver", "state", "L", "nu", "T", "eps", "loading", "clamp", "n_modes", "seed",
                                "tier", "level") if c in df]
            df = df.drop_duplicates(subset=cols, keep="last")
        return df

    # -- claims -------------------------------------------------------------------------------------
    def write_claims(self, df: pd.DataFrame) -> None:
        _write_table(self.claims_path, df)

    def claims(self) -> pd.DataFrame:
        return _read_table(self.claims_path)

    # -- other tables (extreme scenes, work–precision) ----------------------------------------------
    def write_table(self, name: str, df: pd.DataFrame) -> None:
        _write_table(self.root / f"{name}.csv", df)

    def table(self, name: str) -> pd.DataFrame:
        return _read_table(self.root / f"{name}.csv")
