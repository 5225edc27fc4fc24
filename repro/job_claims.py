"""Per-job claims of a results folder: two runs on one store never solve the same job.

``repro.execute.run_jobs`` plans against the store once, but a solve may start hours later (the standard
tier's archive), by which time another ``repro run`` on the same folder may have solved it or be
solving it.  So right before a job is solved, its run claims it: an exclusive, non-blocking ``flock`` of
``<root>/.claims/<row key>``, held until the job's row is stored, then the store is read again.  A job
another process holds is put off and, once every other job of the batch is done, waited for (a line on
stderr every ``REPORT_EVERY`` seconds names the holder, as ``archive.FolderLock`` does); if its row is
then stored it is used, else (the holder died: the kernel released its lock) this run solves it.

The lock file records ``pid=… host=… since=…`` and is removed on release.  A waiter that wins the lock of
a file removed meanwhile (the holder's release) sees that its inode is no longer the path's and tries
again, so a removed file is never held by two processes at once.

NOTE: flock is per open file description: a second claim from the same process fails like another
process's, which the tests use.  flock on NFS is not reliable everywhere: runs on several machines share
a store through Dask (``--executor dask``), not through this.
"""

from __future__ import annotations

import fcntl
import os
import sys
import time
from pathlib import Path
from typing import Callable

from repro.archive import stamp_holder

__all__ = ["JobClaims"]

#: Seconds between the lines a waiter prints.
REPORT_EVERY = 30.0


class JobClaims:
    """The claims this process holds in the results folder ``root`` (``<root>/.claims/``)."""

    def __init__(self, root: Path | str, report: Callable[[str], None] | None = None) -> None:
        self.folder = Path(root) / ".claims"
        self.report = report if report is not None else (lambda msg: print(msg, file=sys.stderr, flush=True))
        self._held: dict[str, int] = {}

    def path(self, key: str) -> Path:
        return self.folder / key.replace("/", "_")

    def holder(self, key: str) -> str:
        """What the holder of ``key`` wrote into its lock file ('unknown' when nothing is recorded)."""
        try:
            return self.path(key).read_text(errors="replace").strip() or "unknown"
        except OSError:
            return "unknown (released)"

    def claim(self, key: str) -> bool:
        """Claim job ``key`` for this process; False if another claim holds it (never blocks)."""
        if key in self._held:
            return True
        self.folder.mkdir(parents=True, exist_ok=True)
        path = self.path(key)
        while True:
            fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o666)
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                os.close(fd)
                return False
            if _same_file(fd, path):
                break
            os.close(fd)  # the file we locked was released and removed meanwhile: claim the new one
        stamp_holder(fd)
        self._held[key] = fd
        return True

    def release(self, key: str) -> None:
        """Give up the claim of ``key`` (its lock file removed first, then the lock)."""
        fd = self._held.pop(key, None)
        if fd is None:
            return
        try:
            self.path(key).unlink()
        except FileNotFoundError:
            pass
        os.close(fd)

    def release_all(self) -> None:
        for key in list(self._held):
            self.release(key)

    def wait(self, key: str, poll: float = 0.01) -> None:
        """Block until no other process holds ``key`` (then hold nothing), saying who holds it every
        ``REPORT_EVERY`` seconds; the poll doubles from ``poll`` up to 1 s (a held job may take hours)."""
        t0 = time.monotonic()
        nxt = t0 + REPORT_EVERY
        while not self.claim(key):
            now = time.monotonic()
            if now >= nxt:
                self.report(f"waiting for job {key}: another run solves it ({self.holder(key)}); waited "
                            f"{now - t0:.0f} s")
                nxt = now + REPORT_EVERY
            time.sleep(poll)
            poll = min(2.0 * poll, 1.0)
        self.release(key)


def _same_file(fd: int, path: Path) -> bool:
    """Whether the open file ``fd`` is still the file at ``path``."""
    try:
        st = path.stat()
    except FileNotFoundError:
        return False
    fs = os.fstat(fd)
    return (st.st_dev, st.st_ino) == (fs.st_dev, fs.st_ino)
