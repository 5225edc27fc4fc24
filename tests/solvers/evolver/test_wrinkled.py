"""Wrinkled state through Surface Evolver (solvers.evolver.wrinkled), the paper's SE bending model.

Scene: the default ribbon at ε = 2e-7 (ε/ε_c ≈ 0.2).  Against dmesh on the same mesh (same stretching
energy, a different discrete bending energy, an independent minimizer), measured once with
``solvers.dmesh.wrinkled.solve_wrinkled(..., continuation=False)``:
  * ci −2 (h_across = 0.125, 1.4 rows per expected period): the planar state is a certified minimum;
  * ci −1 (h_across = 0.071): certified wrinkles, λ = 0.1613 W, 7 half-waves, U_plane − U = 5.43e-10.
SE measured: ci −2 flat (U = U_plane to 1e-16 relative), ci −1 λ = 0.1614 W, 7 half-waves, gain 5.15e-10,
15 rounds (saddle + hessian_seek while an eigenvalue is below −κ, else plain Newton).
"""

from __future__ import annotations

import pytest

from solvers.api import Resolution, Scene
from solvers.evolver.wrinkled import solve_wrinkled

SCENE = Scene(state="wrinkled", eps=2e-7)
DMESH_LAMBDA_CI_M1 = 0.1613  # dmesh, ci −1, same scene and mesh (module docstring)
DMESH_GAIN_CI_M1 = 5.43e-10


@pytest.fixture(scope="module")
def ci_m1():
    return solve_wrinkled(SCENE, Resolution("ci", -1))


def test_ci_minus_1_is_certified_wrinkled_with_dmesh_wavelength(ci_m1) -> None:
    s = ci_m1
    assert s.meta.converged and s.certificate.certified and s.certificate.n_negative == 0, s.meta.message
    assert s.meta.extra["wrinkled"]
    gain = s.reference_planar_energy - s.energy
    assert gain == pytest.approx(DMESH_GAIN_CI_M1, rel=0.3)
    (b,) = s.branches
    assert b.wavelength == pytest.approx(DMESH_LAMBDA_CI_M1, rel=0.3)
    assert s.h_across == pytest.approx(0.5 / 7)
    assert s.meta.extra["E_bend"] > 0.0


def test_fields_sample_the_full_sheet(ci_m1) -> None:
    import numpy as np

    u = ci_m1.sample_displacement(np.array([0.0, 3.0, -3.0]), np.array([0.0, 0.2, -0.2]))
    s = ci_m1.sample_stress(np.array([0.0]), np.array([0.0]))
    assert np.all(np.isfinite(u)) and u.shape == (3, 3)
    assert s[0, 0] == pytest.approx(SCENE.T, rel=0.1)


def test_ci_minus_2_stays_planar_as_dmesh() -> None:
    s = solve_wrinkled(SCENE, Resolution("ci", -2))
    assert s.meta.converged and s.certificate.certified, s.meta.message
    assert not s.meta.extra["wrinkled"]
    assert s.energy == pytest.approx(s.reference_planar_energy, rel=1e-12)


def test_a_saddle_is_not_reported_as_a_minimum() -> None:
    """No minimization rounds from the planar state + a 1e-9 seed on ci −1 (where it is unstable)."""
    s = solve_wrinkled(SCENE, Resolution("ci", -1), amplitude=1e-9, max_iter=0)
    assert not s.meta.converged and not s.certificate.certified
    assert s.certificate.n_negative > 0 and "a saddle" in s.meta.message


def test_start_from_a_solution_on_the_same_mesh_stays_there(ci_m1) -> None:
    """``start_from`` (mesh continuation) sampled on its own mesh: the minimum again, in a few rounds."""
    s = solve_wrinkled(SCENE, Resolution("ci", -1), start_from=ci_m1)
    assert s.meta.converged, s.meta.message
    assert s.energy == pytest.approx(ci_m1.energy, rel=1e-12)
    assert s.meta.iterations < ci_m1.meta.iterations and s.meta.extra["start_from"] == "ci-1"


def test_solve_continues_each_level_from_the_wrinkled_minimum_below(monkeypatch) -> None:
    """``solve``: the base level from the seed, each level above from the level below where that one is
    converged and wrinkled, else from the seed (the SE runs replaced by a record of the calls)."""
    from types import SimpleNamespace

    from solvers.evolver import wrinkled as SW

    calls = []

    def fake(scene, resolution, start_from=None, **_):
        calls.append((resolution.level, None if start_from is None else start_from.level))
        wrinkled = resolution.level > flat_up_to
        return SimpleNamespace(level=resolution.level, meta=SimpleNamespace(
            converged=True, extra={"wrinkled": wrinkled}))

    monkeypatch.setattr(SW, "solve_wrinkled", fake)
    flat_up_to = -99
    SW.solve(SCENE, Resolution("ci", 1))
    base = SW.CONTINUATION_BASE
    assert calls == [(base, None)] + [(lv, lv - 1) for lv in range(base + 1, 2)]
    calls.clear()
    flat_up_to = base  # the base level stays flat: the next one starts from the seed
    SW.solve(SCENE, Resolution("ci", base + 1))
    assert calls == [(base, None), (base + 1, None)]
    calls.clear()
    SW.solve(SCENE, Resolution("ci", base))
    assert calls == [(base, None)]
