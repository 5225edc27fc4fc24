"""The solvers' kept intermediates packed into the committed store and restored on another machine
(``repro.kept_points``, issue 20): newest first within the budget, byte-for-byte and age-for-age back,
never over a file that is there, deterministic, sealed and audited with the tables."""

from __future__ import annotations

import io
import os
import tarfile
import lzma
from pathlib import Path

import numpy as np
import pytest

from repro import archive_audit as A
from repro import kept_points as K
from repro.results import Store


def _keep_folder(root: Path, version: str = "fem-abc1234567", n: int = 3) -> Path:
    folder = root / "keep" / version
    folder.mkdir(parents=True)
    rng = np.random.default_rng(0)
    for i in range(n):  # incompressible fields, 80 kB each; file i is i × 100 s old → file 0 the newest
        p = folder / f"{i:040x}.npz"
        np.savez(p, raw_zeta=rng.standard_normal(10_000))
        os.utime(p, (1e9 - 100 * i, 1e9 - 100 * i))
    return folder


def test_pack_keeps_the_newest_within_the_budget_and_unpack_restores_them(tmp_path) -> None:
    src = tmp_path / "a"
    folder = _keep_folder(src)
    one = len(lzma.compress((folder / f"{0:040x}.npz").read_bytes(), preset=6))
    assert K.pack(src, {"v": folder}, budget=int(2.5 * one)) == {"fem-abc1234567.tar.xz": 2}
    packed = K.pack_path(src, folder).read_bytes()
    K.pack(src, {"v": folder}, budget=int(2.5 * one))
    assert K.pack_path(src, folder).read_bytes() == packed  # deterministic

    dst = tmp_path / "b"  # another machine: the committed pack, no keep folder
    (dst / K.KEPT_DIR).mkdir(parents=True)
    (dst / K.KEPT_DIR / "fem-abc1234567.tar.xz").write_bytes(packed)
    target = dst / "keep" / "fem-abc1234567"
    assert K.unpack(dst, {"v": target}) == {"fem-abc1234567.tar.xz": 2}
    for i in (0, 1):  # the two newest, the same bytes and the same age
        name = f"{i:040x}.npz"
        assert (target / name).read_bytes() == (folder / name).read_bytes()
        assert (target / name).stat().st_mtime == (folder / name).stat().st_mtime
    assert not (target / f"{2:040x}.npz").exists()
    # repacked there: the same bytes, so a sitting that changed nothing commits nothing
    K.pack(dst, {"v": target}, budget=int(2.5 * one))
    assert (dst / K.KEPT_DIR / "fem-abc1234567.tar.xz").read_bytes() == packed
    # a file that is there is never overwritten
    (target / f"{0:040x}.npz").write_bytes(b"mine")
    assert K.unpack(dst, {"v": target}) == {"fem-abc1234567.tar.xz": 0}
    assert (target / f"{0:040x}.npz").read_bytes() == b"mine"


def test_pack_removes_the_packs_of_the_solvers_other_versions_only(tmp_path) -> None:
    folder = _keep_folder(tmp_path, "fem-new0000001", n=1)
    kept = tmp_path / K.KEPT_DIR
    kept.mkdir()
    (kept / "fem-old0000001.tar.xz").write_bytes(b"x")
    (kept / "dmesh-old0000001.tar.xz").write_bytes(b"y")
    K.pack(tmp_path, {"v": folder})
    assert sorted(p.name for p in kept.iterdir()) == ["dmesh-old0000001.tar.xz", "fem-new0000001.tar.xz"]


@pytest.mark.parametrize("name", ["../escape.npz", "sub/0000000000.npz", "notes.txt"])
def test_unpack_refuses_a_member_that_is_not_a_kept_file(tmp_path, name) -> None:
    buf = io.BytesIO()
    with tarfile.open(fileobj=buf, mode="w") as tar:
        info = tarfile.TarInfo(name)
        info.size = 3
        tar.addfile(info, io.BytesIO(b"bad"))
    (tmp_path / K.KEPT_DIR).mkdir()
    (tmp_path / K.KEPT_DIR / "fem-abc1234567.tar.xz").write_bytes(lzma.compress(buf.getvalue()))
    with pytest.raises(ValueError, match="is not a kept file"):
        K.unpack(tmp_path, {"v": tmp_path / "keep" / "fem-abc1234567"})
    assert not (tmp_path / "escape.npz").exists() and not (tmp_path / "keep").exists()


def test_an_edited_or_missing_pack_fails_the_audit(tmp_path) -> None:
    folder = tmp_path / "standard"
    Store(folder)  # an empty store: the packs alone are what is sealed
    K.pack(folder, {"v": _keep_folder(folder, n=1)})
    A.write_manifest(folder)
    assert A.read_manifest(folder)["kept"]["files"] == 1
    assert A.audit(folder, resolve=False).ok
    pack = folder / K.KEPT_DIR / "fem-abc1234567.tar.xz"
    data = bytearray(pack.read_bytes())
    data[-20] ^= 1
    pack.write_bytes(bytes(data))
    rep = A.audit(folder, resolve=False)
    assert not rep.ok and any("kept: 1 files that do not match ARCHIVE.json" in f for f in rep.failures)
    pack.unlink()
    assert not A.audit(folder, resolve=False).ok


def test_a_standard_run_restores_the_packs_first_and_packs_what_it_kept(tmp_path, monkeypatch) -> None:
    """``run --tier standard``: the committed pack is in the keep folder before the first solve, and what the
    run kept is packed (and sealed) at its end, also when it is interrupted."""
    import repro.run as R
    from repro.versions import solver_version

    store = tmp_path / "standard"
    old = _keep_folder(tmp_path / "elsewhere", f"fem-{solver_version('fem')}", n=1)
    K.pack(store, {"v": old})
    folder = store / "keep" / old.name
    seen = []

    def fake_run(st, expr, tier, solvers, n_workers, quiet, executor):  # type: ignore[no-untyped-def]
        seen.append(sorted(p.name for p in folder.glob("*.npz")))
        np.savez(folder / f"{7:040x}.npz", raw_zeta=np.zeros(3))  # what this run's chain kept
        raise KeyboardInterrupt

    monkeypatch.setattr(R, "_run", fake_run)
    with pytest.raises(KeyboardInterrupt):
        R.run("anything", "standard", ("fem",), base=tmp_path, quiet=True)
    assert seen == [[f"{0:040x}.npz"]]
    with tarfile.open(K.pack_path(store, folder), "r:xz") as tar:
        assert sorted(tar.getnames()) == [f"{0:040x}.npz", f"{7:040x}.npz"]
    assert A.read_manifest(store)["kept"]["files"] == 1 and A.audit(store, resolve=False).ok
