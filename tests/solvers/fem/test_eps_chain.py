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
    larger = 2 * driver.FINE_TIER_BUDGET
    monkeypatch.setattr(driver, "TIME_BUDGET", larger)  # a study's larger bound is kept everywhere
    assert driver.time_budget(Resolution("standard", -1)) == larger


def test_chain_minima_kept_in_the_folder_serve_another_process_with_the_same_numbers(tmp_path, monkeypatch):
    """Across processes (a run resumed in a later sitting): the folder named by ``KEEP_VARIABLE`` holds
    every converged chain point; a process with an empty memo reads it back bit for bit, and a damaged
    file or one written for another key is recomputed, never used."""
    from solvers.fem import KEEP_VARIABLE

    monkeypatch.setenv(KEEP_VARIABLE, str(tmp_path / "keep"))
    mesh = MESH[0]
    EC.clear_memo()
    cold = EC.solve_class_continued(TARGET, mesh, 1)
    names = sorted(p.name for p in (tmp_path / "keep").iterdir())
    assert [n[-4:] for n in names] == [".npz", ".npz"]  # EPS_TOP's minimum and the scene's own
    files = [p for p in (tmp_path / "keep").iterdir()
             if repr(float(EC.EPS_TOP)) in str(np.load(p)["description"])]
    assert len(files) == 1
    EC.clear_memo()  # what a new process has
    warm = EC.solve_class_continued(TARGET, mesh, 1)
    assert warm.info["eps_chain_points_solved"] == 1
    assert warm.energy == cold.energy and warm.eps_c == cold.eps_c
    assert all(np.array_equal(warm.raw[k], cold.raw[k]) for k in cold.raw)

    files[0].write_bytes(b"half a file")  # damaged: recomputed and rewritten
    EC.clear_memo()
    again = EC.solve_class_continued(TARGET, mesh, 1)
    assert again.info["eps_chain_points_solved"] == 2 and again.energy == cold.energy
    with np.load(files[0]) as z:
        assert float(z["eps_c"]) == cold.eps_c
        other = {k: z[k] for k in z.files}
    other["description"] = np.array("another key")
    np.savez(files[0], **other)
    EC.clear_memo()
    assert EC.solve_class_continued(TARGET, mesh, 1).info["eps_chain_points_solved"] == 2
    assert sorted(p.name for p in (tmp_path / "keep").iterdir()) == names  # no temporaries left
    EC.clear_memo()


def test_without_the_variable_nothing_is_written(tmp_path, monkeypatch):
    from solvers.fem import KEEP_VARIABLE

    monkeypatch.delenv(KEEP_VARIABLE, raising=False)
    monkeypatch.chdir(tmp_path)
    EC.clear_memo()
    EC.solve_class_continued(TARGET, MESH[0], 1)
    assert list(tmp_path.iterdir()) == []
    EC.clear_memo()


def test_the_chain_allows_the_fine_tiers_more_newton_steps(monkeypatch):
    """Each class solve along the chain gets ``EC.MAX_ITERATIONS`` steps (the ci tier: newton's 200)."""
    from solvers.fem import newton

    seen = []
    real = EC.solve_class
    monkeypatch.setattr(EC, "solve_class",
                        lambda *a, **k: seen.append(k.get("max_iterations")) or real(*a, **k))
    EC.clear_memo()
    EC.solve_class_continued(TARGET, MESH[0], 1)
    assert seen == [EC.MAX_ITERATIONS] * 2 and EC.MAX_ITERATIONS > newton.MAX_ITERATIONS
    EC.clear_memo()


def _mesh_of(resolution: Resolution) -> tuple[np.ndarray, np.ndarray]:
    """Small stand-ins for the standard tier's meshes: level −1 is MESH[0]; each level has twice the
    y lines of the one below, and level −2 half of MESH[0]'s x lines."""
    x, y = MESH[0]
    for _ in range(resolution.level + 1):
        y = np.sort(np.concatenate([y, 0.5 * (y[1:] + y[:-1])]))
    return (x[::2] if resolution.level <= -2 else x), y


def test_the_companion_mesh_has_the_levels_rows_and_coarser_x_lines():
    level0 = _mesh_of(Resolution("standard", 0))
    below = _mesh_of(Resolution("standard", EC.COMPANION_X_FLOOR))
    comp = EC.companion_mesh(Resolution("standard", 0), _mesh_of)
    assert np.array_equal(comp[1], level0[1]) and np.array_equal(comp[0], below[0])
    assert comp[0].size < level0[0].size
    floor = Resolution("standard", EC.COMPANION_X_FLOOR)
    assert all(np.array_equal(a, b) for a, b in zip(EC.companion_mesh(floor, _mesh_of), _mesh_of(floor)))


def test_a_fine_level_is_polished_from_its_companions_chain(tmp_path, monkeypatch):
    """Level 0's class solve is the chain on its companion mesh down to the scene's ε, prolonged, then
    Newton on level 0 — the same numbers whether the companion's minimum is solved in the call or read
    from the keep folder (another process)."""
    from solvers.fem import KEEP_VARIABLE
    from solvers.fem.wrinkled.class_solve import solve_class
    from solvers.fem.wrinkled.field import prolong

    res = Resolution("standard", 0)
    comp, fine = EC.companion_mesh(res, _mesh_of), _mesh_of(res)
    monkeypatch.delenv(KEEP_VARIABLE, raising=False)
    EC.clear_memo()
    chained = EC.solve_class_continued(TARGET, comp, 1)
    by_hand = solve_class(TARGET, [fine], 1, start_raw=prolong(chained.raw, comp, fine))
    assert by_hand.result.converged

    monkeypatch.setenv(KEEP_VARIABLE, str(tmp_path))
    EC.clear_memo()
    cold = EC.solve_class_fine(TARGET, res, _mesh_of, 1)
    assert "companion mesh" in cold.label and cold.info["eps_chain_points_solved"] == 2
    assert cold.info["eps_chain_points_unconverged"] == 0.0  # the chain's counts, all three
    assert cold.label.count("ζ y-even") == 1  # the class said once
    assert cold.info["companion_x_nodes"] == comp[0].size
    assert cold.energy == by_hand.energy and cold.eps_c == chained.eps_c

    EC.clear_memo()  # another process: the companion's minimum at this ε comes from the folder
    warm = EC.solve_class_fine(TARGET, res, _mesh_of, 1)
    assert warm.info["eps_chain_points_solved"] == warm.info["eps_chain_points_unconverged"] == 0.0
    assert warm.energy == cold.energy
    assert all(np.array_equal(warm.raw[k], cold.raw[k]) for k in cold.raw)
    floor = EC.solve_class_fine(TARGET, Resolution("standard", EC.COMPANION_X_FLOOR), _mesh_of, 1)
    assert "continued in ε" in floor.label and "companion" not in floor.label
    EC.clear_memo()


def test_the_driver_polishes_the_standard_tiers_level_0_from_its_companion(monkeypatch):
    monkeypatch.setattr(driver, "wrinkle_nodes", lambda L, r: _mesh_of(r))
    EC.clear_memo()
    sol = driver.solve_wrinkled(TARGET, Resolution("standard", 0), parities=(1,))
    assert "companion mesh" in sol.meta.message
    comp = EC.companion_mesh(Resolution("standard", 0), _mesh_of)
    assert sol.diagnostics["companion_x_nodes_y_even"] == pytest.approx(comp[0].size)
    EC.clear_memo()


def test_a_chain_point_that_does_not_converge_is_not_kept_and_the_chain_goes_on(tmp_path, monkeypatch):
    """No fall-back to the scene's own start (which failed at a small ε on a fine mesh): the next point
    starts from the unconverged state, and the point is not kept (a rerun solves it again)."""
    import dataclasses

    from solvers.fem import KEEP_VARIABLE

    monkeypatch.setenv(KEEP_VARIABLE, str(tmp_path))
    real, starts = EC.solve_class, []

    def first_point_stalls(scene, meshes, py, **kw):
        starts.append(kw.get("start_raw") is not None)
        cs = real(scene, meshes, py, **kw)
        if scene.eps == EC.EPS_TOP:
            cs = dataclasses.replace(cs, result=dataclasses.replace(cs.result, converged=False))
        return cs

    monkeypatch.setattr(EC, "solve_class", first_point_stalls)
    EC.clear_memo()
    cs = EC.solve_class_continued(TARGET, MESH[0], 1)
    assert starts == [False, True]  # the target from the stalled point's state, no own start
    assert cs.result.converged and cs.info["eps_chain_points_unconverged"] == 1.0
    assert "1 of them not converged" in cs.label
    assert len(list(tmp_path.iterdir())) == 1  # the target's minimum only
    EC.clear_memo()
