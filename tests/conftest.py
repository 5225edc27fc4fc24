"""Shared fixtures: one results store per test session, filled lazily by the claims that run."""

from __future__ import annotations

import pytest

from repro.results import Store


@pytest.fixture(scope="session")
def claims_store(tmp_path_factory) -> Store:
    return Store(tmp_path_factory.mktemp("results") / "ci")
