"""The solvers' kept intermediates, committed with the archive (issue 20).

``<store>/keep/<solver>-<version>/`` (``repro.solver_keep``) is git-ignored: it lives on the machine that
ran the archive, and a fresh machine lost hours of fem ε-chain minima with it (2026-12-21).  So each run
of an archived tier ends with ``pack``: every current keep folder's files, newest first within
``PACK_BUDGET`` bytes (xz), go into ``<store>/kept/<solver>-<version>.tar.xz``, which is committed and
sealed with the tables (``archive_audit``); packs of versions no longer current are removed.  A run
starts with ``unpack``: the current version's pack is extracted into its keep folder, never over a file
that is there.  A pack of another version is never read (its name is the version), and the solver checks
each file it reads against its key (``solvers.fem.wrinkled.eps_chain``): a file it cannot use is
recomputed, never trusted.

NOTE: measured on a fem standard −1 chain point (3 fields of 74 × 298 float64): 531 kB as ``.npz``,
138 kB with xz (preset 6), 277 kB with zlib 9; xz is in the standard library.  Newest first, because a
chain's newest point is its deepest (the smallest ε reached), the one a resumed chain starts from.
"""

from __future__ import annotations

import io
import lzma
import os
import re
import tarfile
from pathlib import Path
from typing import Mapping

from repro.archive import atomic_write_bytes

__all__ = ["KEPT_DIR", "PACK_BUDGET", "pack", "unpack", "pack_path"]

#: The committed folder of the packs, inside the store.
KEPT_DIR = "kept"
#: The most all packs of a store may hold, in bytes (the committed store's budget is 50 MB, its tables
#: and profiles ≈ 20 MB of it on 2026-12-21).
PACK_BUDGET = 12 * 2**20
#: A kept file's name: what a solver writes in its keep folder and a pack may hold (no paths).
_NAME = re.compile(r"[0-9a-f]{8,64}\.npz")


def pack_path(root: Path, folder: Path) -> Path:
    """The pack of the keep folder ``folder`` (``keep/<solver>-<version>``) in the store ``root``."""
    return Path(root) / KEPT_DIR / f"{Path(folder).name}.tar.xz"


def _tar_xz(files: list[Path]) -> bytes:
    """A deterministic .tar.xz of ``files`` (by name; each member's mtime kept, owner and mode fixed)."""
    buf = io.BytesIO()
    with tarfile.open(fileobj=buf, mode="w", format=tarfile.PAX_FORMAT) as tar:
        for f in sorted(files, key=lambda p: p.name):
            info = tarfile.TarInfo(f.name)
            data = f.read_bytes()
            info.size, info.mtime, info.mode = len(data), int(f.stat().st_mtime), 0o644
            tar.addfile(info, io.BytesIO(data))
    return lzma.compress(buf.getvalue(), preset=6)


def pack(root: Path | str, folders: Mapping[str, Path], budget: int = PACK_BUDGET) -> dict[str, int]:
    """Write the pack of each keep folder in ``folders`` (as ``solver_keep.keep_folders`` yields them) that
    holds files: its newest files whose compressed sizes fit ``budget`` bytes, shared over the folders in
    proportion to their sizes.  Removes the packs in ``<root>/kept/`` of the same solvers' other versions.
    Returns {pack name: files packed}."""
    root = Path(root)
    current = {pack_path(root, f).name for f in folders.values()}
    solvers = {Path(f).name.rsplit("-", 1)[0] for f in folders.values()}
    for old in sorted((root / KEPT_DIR).glob("*.tar.xz")) if (root / KEPT_DIR).is_dir() else []:
        if old.name not in current and old.name.rsplit("-", 1)[0] in solvers:
            old.unlink()
    files = {f: sorted((p for p in Path(f).glob("*.npz") if _NAME.fullmatch(p.name)),
                       key=lambda p: p.stat().st_mtime, reverse=True) for f in folders.values()}
    total = sum(p.stat().st_size for fs in files.values() for p in fs) or 1
    packed: dict[str, int] = {}
    for folder, fs in files.items():
        if not fs:
            continue
        share = budget * sum(p.stat().st_size for p in fs) / total
        chosen, used = [], 0
        for p in fs:  # newest first, each file's own compressed size against the share
            size = len(lzma.compress(p.read_bytes(), preset=6))
            if used + size > share:
                break
            chosen.append(p)
            used += size
        if chosen:
            target = pack_path(root, folder)
            target.parent.mkdir(parents=True, exist_ok=True)
            atomic_write_bytes(target, _tar_xz(chosen))
            packed[target.name] = len(chosen)
    return packed


def unpack(root: Path | str, folders: Mapping[str, Path]) -> dict[str, int]:
    """Extract the pack of each keep folder in ``folders`` into it, file by file, never over a file that is
    there; a member that is not a plain kept file (``_NAME``) is refused with ``ValueError``.  Returns
    {pack name: files extracted}."""
    out: dict[str, int] = {}
    for folder in folders.values():
        path = pack_path(Path(root), folder)
        if not path.is_file():
            continue
        n = 0
        with tarfile.open(path, mode="r:xz") as tar:
            for m in tar.getmembers():
                if not (m.isfile() and _NAME.fullmatch(m.name)):
                    raise ValueError(f"{path}: member {m.name!r} is not a kept file (<hex digest>.npz); "
                                     f"remove the pack, or restore it from git")
                target = Path(folder) / m.name
                if target.exists():
                    continue
                data = tar.extractfile(m)
                assert data is not None  # a regular file
                target.parent.mkdir(parents=True, exist_ok=True)
                atomic_write_bytes(target, data.read())
                os.utime(target, (m.mtime, m.mtime))  # its age, for the next pack's newest-first order
                n += 1
        out[path.name] = n
    return out
