"""Every test here runs the ``evolver`` binary; without it they are skipped with that reason."""

from __future__ import annotations

import pytest

from solvers.evolver.runner import evolver_path


def pytest_configure(config):
    config.addinivalue_line("markers", "needs_no_evolver: an se test that runs without the evolver binary")


def pytest_collection_modifyitems(config, items):
    if evolver_path() is not None:
        return
    skip = pytest.mark.skip(reason="evolver not on PATH (apt-get install evolver-nox)")
    for item in items:
        if "tests/solvers/evolver/" in str(item.fspath) and "needs_no_evolver" not in item.keywords:
            item.add_marker(skip)
