"""ε continuation of the fem wrinkled state (``solvers.fem.wrinkled.eps_chain``): the chain is the scene's
own, a kept chain point and a recomputed one give the same numbers, and the ci tier never uses it."""

from __future__ import annotations

import numpy as np
import pytest

from solvers import get_solver
from solvers.api import Resolution, Scene
from solvers.fem.wrinkled import driver
from solvers.fem.wrinkled import eps_chain as EC

from .test_wrinkled import MESH

TARGET = Scene(state="wrinkled", eps=EC.EPS_TOP / EC.RATIO)  # chain: EPS_TOP, then the target


def test_the_chain_is_a_fixed_geometric_grid_ending_at_the_scene():
    pts = EC.chain(1e-9)
    assert pts[0] == EC.EPS_TOP and pts[-1] == 1e-9
    assert np.allclose(np.array(pts[1:-1]) / np.array(pts[:-2]), 1.0 / EC.RATIO)
    assert pts[-2] > 1e-9 >= pts[-2] / EC.RATIO
    on_grid = EC.EPS_TOP / EC.RATIO**8  # 9.31e-10: the paper's smallest ε/ε_c, on the grid
    assert EC.chain(on_grid) == [EC.EPS_TOP / EC.RATIO**k for k in range(8)] + [on_grid]
    assert EC.chain(2 * EC.EPS_TOP) == [2 * EC.EPS_TOP]


def test_only_the_fine_tiers_and_the_default_start_use_it():
    assert EC.uses_chain(TARGET, Resolution("standard", -1))
    assert not EC.uses_chain(TARGET, Resolution("ci", 0))  # the ci tier's rows are not affected
    assert not EC.uses_chain(TARGET.replace(start="sine3"), Resolution("standard", -1))
    assert not EC.uses_chain(TARGET.replace(eps=2 * EC.EPS_TOP), Resolution("standard", -1))


def test_a_kept_chain_point_gives_the_numbers_of_a_recomputed_one():
    """The row of a scene does not depend on what the process solved before it."""
    mesh = MESH[0]
    EC.clear_memo()
    cold = EC.solve_class_continued(TARGET, mesh, 1)
    assert cold.result.converged, cold.result.message
    assert cold.info["eps_chain_points_solved"] == 2 and "continued in ε" in cold.label
    warm = EC.solve_class_continued(TARGET, mesh, 1)  # EPS_TOP's minimum kept
    assert warm.info["eps_chain_points_solved"] == 1
    assert warm.energy == cold.energy
    assert all(np.array_equal(warm.raw[k], cold.raw[k]) for k in cold.raw)
    assert np.isfinite(cold.eps_c) and warm.eps_c == cold.eps_c
    get_solver("fem").release_caches()
    assert EC._MEMO == {}


def test_the_driver_goes_along_the_chain_on_the_standard_tier(monkeypatch):
    monkeypatch.setattr(driver, "wrinkle_nodes", lambda L, r: MESH[0])
    EC.clear_memo()
    sol = driver.solve_wrinkled(TARGET, Resolution("standard", -2), parities=(1,))
    assert "continued in ε" in sol.meta.message
    assert sol.diagnostics["eps_chain_points_solved_y_even"] == pytest.approx(2.0)
    ci = driver.solve_wrinkled(TARGET, Resolution("ci", -2), parities=(1,))
    assert "continued in ε" not in ci.meta.message


def test_the_fine_tiers_have_the_larger_cost_bound(monkeypatch):
    assert driver.time_budget(Resolution("ci", 0)) == driver.TIME_BUDGET
    assert driver.time_budget(Resolution("standard", -1)) == driver.FINE_TIER_BUDGET > driver.TIME_BUDGET
    monkeypatch.setattr(driver, "TIME_BUDGET", 5000.0)  # a study's larger bound is kept everywhere
    assert driver.time_budget(Resolution("standard", -1)) == 5000.0
