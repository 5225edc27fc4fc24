"""The files of a results folder: written atomically, read back verified.

- tables (``write_table``/``read_table``): CSV ending in ``# sha256=<digest of the lines above>``.
- ``FolderLock``: the folder's ``.lock``, which records who holds it; a waiter says so every few seconds.
- ``clean_temporaries``: the temporary files a killed writer left (``TEMP_GLOBS``; never one a live
  writer holds, never any other file).

- ``atomic_write_bytes``: temporary file in the same folder, fsync, ``os.replace`` — a reader sees the
  old file or the whole new one, never half of it.
- arrays (``profiles/<row key>.npz``, ``fields/<row key>.npz``): compressed NumPy archives; a damaged
  one raises ``ResultsCorrupt`` naming the file (never a ``BadZipFile``).
- solutions (``solutions/<solve key>.sol``): what a solve produced — the solver's ``Solution``,
  cloudpickled (its samplers are closures over the solver's fields) and zlib-compressed, behind a header
  with the SHA-256 of the payload.  The harness recomputes observables from it when only the
  observables' code changed (``repro.execute``).  A damaged or unreadable solution is reported as
  missing (``None``): it is solved again, nothing is read from it.

NOTE: unpickling runs code named in the file; read solutions only from results folders you (or your
CI) wrote, as with any pickle.
"""

from __future__ import annotations

import datetime as _dt
import fcntl
import hashlib
import io
import os
import socket
import sys
import tempfile
import time
import zipfile
import zlib
from pathlib import Path
from typing import Any, Iterable, Mapping

import numpy as np

__all__ = ["ResultsError", "ResultsCorrupt", "atomic_write_bytes", "unlink_quietly", "clean_temporaries",
           "FolderLock", "arrays_problem", "write_table", "read_table", "tail_digest", "TEMP_GLOBS",
           "write_arrays", "read_arrays", "pack_solution", "unpack_solution", "write_solution",
           "read_solution", "SOLUTION_MAGIC", "stamp_holder"]


class ResultsError(RuntimeError):
    """A results folder or file that cannot be used as it is (the message says which, and what to do)."""


class ResultsCorrupt(ResultsError):
    """A results file does not match its checksum (truncated, or edited by hand)."""


_UMASK: int | None = None


def _file_mode() -> int:
    """0o666 less the process umask: the mode ``open()`` would give (``mkstemp`` gives 0o600)."""
    global _UMASK
    if _UMASK is None:
        _UMASK = os.umask(0o022)
        os.umask(_UMASK)
    return 0o666 & ~_UMASK


#: Names of the temporary files this package writes beside their targets (``atomic_write_bytes``:
#: ``.<name>.<random>.tmp``; ``Store.check_writable``'s probe; ``repro.export``'s ``.<key>.tmp.vtu``).
TEMP_GLOBS: tuple[str, ...] = (".*.tmp", ".probe.*", ".*.tmp.vtu")


def atomic_write_bytes(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` so that readers see either the old file or the whole new one.

    The file gets the user's usual permissions (not ``mkstemp``'s 0600).  An ``OSError`` carries
    ``path`` as its filename (a full disk fails in ``write``, whose error names no file).  The temporary
    file (``.<name>.<random>.tmp``) is ``flock``-ed while it is written, so that ``clean_temporaries``
    can tell one a live writer holds from one a killed writer left.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as fh:
            fcntl.flock(fh.fileno(), fcntl.LOCK_EX)  # released when the file is closed (or we die)
            os.fchmod(fh.fileno(), _file_mode())
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except OSError as exc:
        unlink_quietly(tmp)
        if exc.errno is not None and exc.filename is None:
            raise OSError(exc.errno, exc.strerror, str(path)) from exc
        raise
    except BaseException:
        unlink_quietly(tmp)
        raise


def unlink_quietly(path: str | Path) -> None:
    try:
        os.unlink(path)
    except FileNotFoundError:
        pass


def clean_temporaries(folders: Iterable[Path], before: float) -> list[Path]:
    """Delete the temporary files (``TEMP_GLOBS``) in ``folders`` that a killed writer left: last modified
    before ``before`` (a ``time.time()``, e.g. the start of this run) and not ``flock``-ed by a live
    writer.  Returns the files deleted.  Nothing else is ever touched."""
    gone = []
    for folder in folders:
        if not Path(folder).is_dir():
            continue
        for pattern in TEMP_GLOBS:
            for p in Path(folder).glob(pattern):
                try:
                    if not p.is_file() or p.stat().st_mtime >= before:
                        continue
                    fd = os.open(p, os.O_RDONLY)
                except OSError:
                    continue
                try:
                    fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)  # a live writer holds it: keep it
                except OSError:
                    continue
                else:
                    unlink_quietly(p)
                    gone.append(p)
                finally:
                    os.close(fd)
    return gone


class FolderLock:
    """An exclusive ``flock`` of ``path`` (a folder's ``.lock``) that says who holds it: the holder writes
    ``pid=<pid> host=<host> since=<UTC time>`` into the file, and a waiter prints one line on stderr every
    ``report_every`` seconds, naming the holder and how long it has waited (a held lock never makes a run
    wait silently)."""

    #: Seconds before the first line, and between lines, while waiting.
    report_every = 5.0

    def __init__(self, path: Path, report: Any = None) -> None:
        self.path = Path(path)
        self.report = report if report is not None else (lambda msg: print(msg, file=sys.stderr, flush=True))
        self._fd: int | None = None

    def holder(self) -> str:
        """What the holder wrote into the lock file ('unknown' when nothing is recorded)."""
        try:
            text = self.path.read_text(errors="replace").strip()
        except OSError:
            text = ""
        return text or "unknown (no pid recorded)"

    def __enter__(self) -> "FolderLock":
        fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o666)
        t0 = time.monotonic()
        nxt, pause = t0 + self.report_every, 0.001
        try:
            while True:
                try:
                    fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
                    break
                except BlockingIOError:
                    now = time.monotonic()
                    if now >= nxt:
                        self.report(f"waiting for the lock {self.path}: held by {self.holder()}; waited "
                                    f"{now - t0:.0f} s (another run writing into this results folder; "
                                    f"it is released when that process exits)")
                        nxt = now + self.report_every
                    time.sleep(pause)
                    pause = min(2 * pause, 0.05)
            try:
                stamp_holder(fd)
            except OSError:
                pass  # who holds it is information, not a condition of holding it
        except BaseException:
            os.close(fd)
            raise
        self._fd = fd
        return self

    def __exit__(self, *exc: object) -> None:
        if self._fd is not None:
            os.close(self._fd)  # releases the lock
            self._fd = None


def stamp_holder(fd: int) -> None:
    """Write ``pid=<pid> host=<host> since=<UTC time>`` into the held lock file ``fd`` (who holds it)."""
    os.ftruncate(fd, 0)
    stamp = _dt.datetime.now(_dt.timezone.utc).strftime("%Y-%m-%d %H:%M:%S UTC")
    os.pwrite(fd, f"pid={os.getpid()} host={socket.gethostname()} since={stamp}\n".encode(), 0)


def write_arrays(path: Path, arrays: Mapping[str, Any]) -> str:
    """Named arrays as a compressed ``.npz``, written atomically; returns the SHA-256 of the file (its
    row records it, so that a damaged or replaced file is told from the one written)."""
    buf = io.BytesIO()
    np.savez_compressed(buf, **{k: np.asarray(v) for k, v in arrays.items()})
    data = buf.getvalue()
    atomic_write_bytes(path, data)
    return hashlib.sha256(data).hexdigest()


def arrays_problem(path: Path, digest: Any, status: str) -> str | None:
    """Why the arrays a row records at ``path`` cannot be read, or None when they can (or it records
    none: ``digest`` "none").  ``digest``: the SHA-256 that ``write_arrays`` returned, as the row
    recorded it; a row stored before digests were recorded (``digest`` missing) is expected to have
    arrays when its ``status`` is ok or under-resolved (every state's observables return profiles),
    and its file is then checked by reading it."""
    recorded = isinstance(digest, str) and digest != "nan"
    if digest == "none" or (not recorded and status not in ("ok", "under-resolved")):
        return None
    if not path.exists():
        return f"{path} is missing (deleted?)"
    if not recorded:
        try:
            read_arrays(path, "")
        except ResultsCorrupt as exc:
            return str(exc).rstrip("; ")
        return None
    if hashlib.sha256(path.read_bytes()).hexdigest() != digest:
        return f"{path} is damaged (it does not match the SHA-256 its row records)"
    return None


def read_arrays(path: Path, remedy: str) -> dict[str, np.ndarray]:
    """The arrays at ``path`` ({} if there is no file); ``ResultsCorrupt`` (with ``remedy``) if damaged."""
    if not path.exists():
        return {}
    try:
        with np.load(path) as z:
            return {k: z[k] for k in z.files}
    except (zipfile.BadZipFile, ValueError, OSError, EOFError) as exc:
        raise ResultsCorrupt(f"{path} is damaged ({type(exc).__name__}: {exc}); {remedy}") from exc


# -- tables: CSV behind a checksum line ------------------------------------------------------------
_TRAILER = b"# sha256="


def write_table(path: Path, df: Any) -> str:
    """Write ``df`` with its checksum line; return the digest (the table's identity)."""
    # NOTE: the checksum travels inside the same file, so one atomic replace covers data and checksum
    # together: a kill at any instant leaves either the old table or the new one, both verifiable.
    data = df.to_csv(index=False).encode()
    digest = hashlib.sha256(data).hexdigest()
    atomic_write_bytes(path, data + _TRAILER + digest.encode() + b"\n")
    return digest


#: Columns whose names end so are identities (row and solve keys, code versions): read as text.  A
#: version is a hex digest, and pandas read "31020e0716" as the float 3.1e+720 = inf (found 2026-12-20,
#: when a real code version had that form: test_executors compared inf with the version it wrote).
TEXT_SUFFIXES = ("key", "version")


def read_table(path: Path, again: str) -> tuple[Any, str | None]:
    """The table at ``path`` and its digest (``None`` when there is no file); ``ResultsCorrupt`` when it
    fails its checksum line (``again``: what recomputes it once it is moved aside)."""
    import pandas as pd

    try:
        raw = path.read_bytes()
    except (FileNotFoundError, NotADirectoryError):
        return pd.DataFrame(), None
    head, sep, digest = raw.rpartition(_TRAILER)
    text = digest.strip().decode(errors="replace")
    if not sep or text != hashlib.sha256(head).hexdigest():
        raise ResultsCorrupt(f"{path} does not match its checksum line: truncated or edited. Move this one "
                             f"file aside (e.g. `mv {path} {path}.damaged`); nothing else in the folder "
                             f"need go: {again}")
    if not head.strip():
        return pd.DataFrame(), text
    names = pd.read_csv(io.BytesIO(head), nrows=0).columns
    return pd.read_csv(io.BytesIO(head), dtype={c: str for c in names if c.endswith(TEXT_SUFFIXES)}), text


def tail_digest(path: Path) -> str | None:
    """The digest in a table's checksum line, read from its last bytes only (cheap change detection:
    the digest identifies the content, which an mtime of coarse resolution or a reused inode does not)."""
    try:
        with open(path, "rb") as fh:
            size = fh.seek(0, os.SEEK_END)
            fh.seek(max(0, size - 128))
            tail = fh.read()
    except (FileNotFoundError, NotADirectoryError):
        return None
    _, sep, digest = tail.rpartition(_TRAILER)
    return digest.strip().decode(errors="replace") if sep else "<no checksum line>"


#: First line of a stored solution; the second is the SHA-256 of the compressed payload that follows.
SOLUTION_MAGIC = b"ribbon-repro solution v1\n"


def pack_solution(solution: Any) -> bytes:
    """``solution`` as the bytes of a stored solution (cloudpickle, zlib level 1: ≈ 20× smaller than
    the pickle, ≈ 0.05 s per 10 MB), behind the magic line and the payload's SHA-256."""
    import cloudpickle

    payload = zlib.compress(cloudpickle.dumps(solution, protocol=5), 1)
    return SOLUTION_MAGIC + hashlib.sha256(payload).hexdigest().encode() + b"\n" + payload


def unpack_solution(data: bytes) -> Any | None:
    """The solution in ``data``, or None when it fails its checksum or cannot be unpickled (another
    version of a library, a damaged file): the caller then solves again."""
    import pickle

    head, _, rest = data.partition(b"\n")
    digest, _, payload = rest.partition(b"\n")
    if head + b"\n" != SOLUTION_MAGIC or hashlib.sha256(payload).hexdigest().encode() != digest:
        return None
    try:
        return pickle.loads(zlib.decompress(payload))
    except Exception:  # noqa: BLE001 — any failure to rebuild it means: solve again
        return None


def write_solution(path: Path, packed: bytes) -> None:
    """Store a packed solution (``pack_solution``) at ``path``, atomically."""
    atomic_write_bytes(path, packed)


def read_solution(path: Path) -> Any | None:
    """The solution stored at ``path``, or None (no file, or one that ``unpack_solution`` refuses)."""
    try:
        return unpack_solution(path.read_bytes())
    except (FileNotFoundError, NotADirectoryError):
        return None
