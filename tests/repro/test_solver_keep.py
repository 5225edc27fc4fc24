"""``repro.solver_keep``: on the archived tiers each solver that declares ``KEEP_VARIABLE`` is given a
folder of its own code version; elsewhere nothing; the environment is restored; killed writers'
temporaries in it are cleaned by the store."""

from __future__ import annotations

import os
import time

from repro.results import Store
from repro.solver_keep import keep_folders, keep_variable
from repro.versions import solver_version
from solvers.fem import KEEP_VARIABLE


def test_the_archived_tiers_name_a_folder_per_solver_version(tmp_path, monkeypatch):
    monkeypatch.delenv(KEEP_VARIABLE, raising=False)
    with keep_folders(tmp_path, "standard", ("fem", "dmesh", "fem")) as folders:
        expected = tmp_path / "keep" / f"fem-{solver_version('fem')}"
        assert keep_variable("fem") == KEEP_VARIABLE  # the solver's side of the convention
        assert folders == {KEEP_VARIABLE: expected,
                           keep_variable("dmesh"): tmp_path / "keep" / f"dmesh-{solver_version('dmesh')}"}
        assert os.environ[KEEP_VARIABLE] == str(expected)
        assert not (tmp_path / "keep").exists()  # created by a solver that keeps something
    assert KEEP_VARIABLE not in os.environ and keep_variable("dmesh") not in os.environ


def test_the_ci_tier_gets_none_and_a_value_set_before_is_restored(tmp_path, monkeypatch):
    monkeypatch.delenv(KEEP_VARIABLE, raising=False)
    with keep_folders(tmp_path, "ci", ("fem",)) as folders:
        assert folders == {} and KEEP_VARIABLE not in os.environ
    monkeypatch.setenv(KEEP_VARIABLE, "/elsewhere")
    try:
        with keep_folders(tmp_path, "paper", ("fem",)):
            assert os.environ[KEEP_VARIABLE] != "/elsewhere"
            raise RuntimeError("interrupted")
    except RuntimeError:
        pass
    assert os.environ[KEEP_VARIABLE] == "/elsewhere"


def test_a_killed_writers_temporary_in_a_keep_folder_is_cleaned(tmp_path):
    folder = tmp_path / "keep" / "fem-0123456789"
    folder.mkdir(parents=True)
    kept, tmp = folder / "abc.npz", folder / ".abc.4242.tmp"
    kept.write_bytes(b"kept"), tmp.write_bytes(b"half")
    old = time.time() - 60
    os.utime(tmp, (old, old)), os.utime(kept, (old, old))
    assert Store(tmp_path, tier="standard").clean_temporaries() == [tmp]
    assert kept.exists() and not tmp.exists()
