"""The files of a results folder besides its tables: written atomically, read back verified.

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

import hashlib
import io
import os
import tempfile
import zipfile
import zlib
from pathlib import Path
from typing import Any, Mapping

import numpy as np

__all__ = ["ResultsError", "ResultsCorrupt", "atomic_write_bytes", "unlink_quietly", "write_arrays",
           "read_arrays", "pack_solution", "unpack_solution", "write_solution", "read_solution",
           "SOLUTION_MAGIC"]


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


def atomic_write_bytes(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` so that readers see either the old file or the whole new one.

    The file gets the user's usual permissions (not ``mkstemp``'s 0600).  An ``OSError`` carries
    ``path`` as its filename (a full disk fails in ``write``, whose error names no file).
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as fh:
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


def write_arrays(path: Path, arrays: Mapping[str, Any]) -> None:
    """Named arrays as a compressed ``.npz``, written atomically."""
    buf = io.BytesIO()
    np.savez_compressed(buf, **{k: np.asarray(v) for k, v in arrays.items()})
    atomic_write_bytes(path, buf.getvalue())


def read_arrays(path: Path, remedy: str) -> dict[str, np.ndarray]:
    """The arrays at ``path`` ({} if there is no file); ``ResultsCorrupt`` (with ``remedy``) if damaged."""
    if not path.exists():
        return {}
    try:
        with np.load(path) as z:
            return {k: z[k] for k in z.files}
    except (zipfile.BadZipFile, ValueError, OSError, EOFError) as exc:
        raise ResultsCorrupt(f"{path} is damaged ({type(exc).__name__}: {exc}); {remedy}") from exc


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
