"""Shared fixtures: one results store per test session, filled lazily by the claims that run.

``RIBBON_REPRO_TEST_RESULTS=<folder>`` keeps the claim tests' store in ``<folder>/ci`` (to render the
report from the very solves CI judged: ``python -m repro report --results <folder>``); by default it is
a temporary folder.
"""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from repro.results import Store


@pytest.fixture(scope="session")
def claims_store(tmp_path_factory) -> Store:
    keep = os.environ.get("RIBBON_REPRO_TEST_RESULTS")
    root = Path(keep) if keep else tmp_path_factory.mktemp("results")
    return Store(root / "ci")
