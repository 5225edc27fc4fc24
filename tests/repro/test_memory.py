"""Memory of a run (issue 22: the main job's peak resident size went from 1.5 GB to 5.2 GB): the fem
Hessian-structure cache is bounded so that a ci sweep keeps one mesh's structures, not every mesh's, and
the C heap's freed pages are handed back after each solve."""

from __future__ import annotations

from dataclasses import dataclass

import pytest

from repro import executors, observe_job
from solvers.fem import fvk_assembly

MB = 1 << 20


@dataclass
class _P:
    """A stand-in problem: a structure key and the bytes its assembler's index arrays would take."""

    key: tuple
    size: int


@pytest.fixture
def cache(monkeypatch):
    E = fvk_assembly.ElementAssembler
    monkeypatch.setattr(E, "_cache", {})
    monkeypatch.setattr(E, "structure_key", staticmethod(lambda p: p.key))
    monkeypatch.setattr(E, "__init__", lambda self, p: setattr(self, "_size", p.size))
    monkeypatch.setattr(E, "nbytes", property(lambda self: self._size))
    return E


def _solve(E, mesh: str, entry: int) -> list:
    """The lookups of one fem wrinkled solve: 8 structures (two y-classes × four mirror sectors), each
    looked up once (measured on ci −1, ε = 2e-7).  A structure key starts with the mesh (x and y nodes)."""
    return [E.cached(_P((mesh + "-x", mesh + "-y", k), entry)) for k in range(8)]


def _bytes(E) -> int:
    return sum(a.nbytes for a in E._cache.values())


def test_structure_cache_keeps_one_mesh_not_every_mesh(cache):
    E = cache
    assert E.CACHE_BYTES <= 0.6e9  # was 1.5e9: 1.5 GB of index arrays, and as much again resident
    # the ci 0 wrinkled sweep of the claims: L̃ = 8, 4, 16 (index arrays ≈ 66, 33, 132 MB per structure)
    _solve(E, "L8", 66 * MB)
    assert len(E._cache) == 8  # one L̃ = 8 set fits: the ε and T̃ sweeps on that mesh reuse it
    _solve(E, "L4", 33 * MB)
    assert {k[0] for k in E._cache} == {"L4-x"} and len(E._cache) == 8  # a new mesh drops the others
    _solve(E, "L16", 132 * MB)
    # 8 × 132 MB does not fit: an LRU of fewer places would hit nothing, so only the newest is kept
    assert len(E._cache) == 1 and _bytes(E) <= 132 * MB
    # the next solves on one mesh (an ε or T̃ sweep) reuse all 8 of its structures
    _solve(E, "L8", 66 * MB)
    held = dict(E._cache)
    assert all(a is held[("L8-x", "L8-y", k)] for k, a in enumerate(_solve(E, "L8", 66 * MB)))
    assert _bytes(E) <= E.CACHE_BYTES


def test_newest_structure_kept_even_above_the_bound(cache):
    E = cache
    (a,) = [E.cached(_P(("paper", 0), int(E.CACHE_BYTES) + 1))]
    assert list(E._cache.values()) == [a]  # a solve always gets its structure; the rest is evicted


def test_freed_memory_released_after_each_long_solve(monkeypatch):

    calls = []
    monkeypatch.setattr(executors, "release_freed_memory", lambda: calls.append(1))
    for wall in (0.2, 3.0):
        monkeypatch.setattr(observe_job, "solve_and_observe",
                            lambda job, f, p, w=wall: ({"wall_time": w}, {}))
        executors.solve_job(None)  # type: ignore[arg-type]
    assert calls == [1]  # only after the solve of ≥ 1 s


def test_release_freed_memory_is_harmless():
    executors.release_freed_memory()
    executors.release_freed_memory()
