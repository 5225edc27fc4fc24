"""Tension-field (ε = 0) state through Surface Evolver (solvers.evolver.tension_field).

Checks before comparison: the solve leaves the flat saddle (folds, U below the planar U on the same mesh),
it is certified in the full space (recomputed gradient; SE's inertia count of the full Hessian), the
principal stresses are nearly compression-free, the slaving identity Φ² = Δ̃ − νT̃ (Eq. 11) holds to
O(T̃), and the harness's observables accept the Solution.  Against dmesh on the same mesh (same discrete
energy, two independent minimizers): both reach the same fold state.
"""

from __future__ import annotations

import numpy as np
import pytest

from solvers.api import Resolution, Scene
from solvers.evolver.planar import solve_planar
from solvers.evolver.tension_field import solve_tension_field

CI = Resolution("ci", 0)
SCENE = Scene(state="tension_field")


@pytest.fixture(scope="module")
def tf():
    return solve_tension_field(SCENE, CI)


@pytest.fixture(scope="module")
def plane():
    return solve_planar(SCENE.replace(state="planar"), CI, quarter=False)


def _min_principal(sol, x_max: float) -> np.ndarray:
    """σ_min/T̃ on the harness's 321 × 41 sampling grid, restricted to |x| ≤ x_max."""
    X, Y = np.meshgrid(np.linspace(-4, 4, 321), np.linspace(-0.5, 0.5, 41))
    m = np.abs(X.ravel()) <= x_max
    s = sol.sample_stress(X.ravel()[m], Y.ravel()[m])
    return (0.5 * (s[0] + s[1]) - np.sqrt((0.5 * (s[0] - s[1])) ** 2 + s[2] ** 2)) / SCENE.T


def test_converged_and_certified_in_the_full_space(tf) -> None:
    assert tf.meta.converged, tf.meta.message
    assert tf.certificate is not None and tf.certificate.certified and tf.certificate.n_negative == 0
    assert [p["name"] for p in tf.meta.extra["phases"]][:2] == ["quarter", "full-space check"]
    assert tf.meta.extra["folded"]


def test_energy_below_the_planar_state_on_the_same_mesh(tf, plane) -> None:
    assert tf.reference_planar_energy == pytest.approx(plane.energy, rel=1e-12)
    gain = tf.reference_planar_energy - tf.energy
    assert gain > 1e-6 * abs(plane.energy)  # measured 2.4e-8 on U = −3.94e-4 (6e-5 relative)


def test_principal_stresses_nearly_compression_free(tf, plane) -> None:
    """Away from the clamps (|x| ≤ L̃/2 − 1) σ_min ≥ −0.1 × the planar peak compression there (the claims'
    criterion: a tenth of the planar peak counts as none; measured −0.0004 T̃ against −0.0061 T̃) and the
    mean compression falls ≥ 5× (measured 9×).  NOTE: at ci 0 the folds do not yet reach the foot of the
    wrinkled zone, x ≈ 3 … 3.5, where σ_min = −0.0035 T̃ remains (planar −0.0071): the partial folding of
    a coarse mesh that LADDER_SHIFT["tension_field"] = 2 accounts for (benchmarks/RESULTS_se.md)."""
    s_tf, s_pl = _min_principal(tf, 3.0), _min_principal(plane, 3.0)
    assert s_tf.min() >= 0.1 * s_pl.min(), (s_tf.min(), s_pl.min())
    assert np.mean(np.maximum(-s_tf, 0)) <= 0.2 * np.mean(np.maximum(-s_pl, 0))


def test_slaving_identity_holds_to_order_T(tf) -> None:
    phi2, slav = tf.diagnostics["phi2_direct_center"], tf.diagnostics["slaving_center"]
    assert phi2 > 0 and abs(phi2 - slav) <= 3.0 * SCENE.T * phi2
    assert float(tf.confinement(np.array([0.0]))[0]) == pytest.approx(phi2, rel=1e-12)


@pytest.fixture(scope="module")
def dmesh_tf():
    from solvers.dmesh.tension_field import solve_tension_field as dmesh_solve

    return dmesh_solve(SCENE, CI)


def test_same_fold_state_as_dmesh_on_the_same_mesh(tf, dmesh_tf) -> None:
    """Two minimizers of the same discrete energy (Eq. S1 on one mesh): dmesh's negative-curvature Newton
    from a prolonged coarse state, SE's saddle/hessian_seek from the seeded planar start.  Measured: the
    same state, U to 1e-15 and Φ²(0) to 1e-6 relative; the tolerances allow a different fold minimum of
    the same depth (gain to 1 %), not a different physics."""
    d = dmesh_tf
    assert d.meta.converged
    g_se, g_dm = tf.reference_planar_energy - tf.energy, d.reference_planar_energy - d.energy
    assert g_se == pytest.approx(g_dm, rel=1e-2)
    phi2 = d.diagnostics["phi2_direct_center"]
    assert tf.diagnostics["phi2_direct_center"] == pytest.approx(phi2, rel=1e-2)


def test_harness_observables_match_dmesh(tf, dmesh_tf) -> None:
    """The harness's own observables (repro.observables) of both solutions, to the 1 % of the fold-state
    comparison above (Δ̃(0), U, U_plane to far better: they are macroscale and the states coincide)."""
    from repro.states import observe

    o_se, _ = observe(tf)
    o_dm, _ = observe(dmesh_tf)
    for k in ("delta_center", "U", "U_plane", "phi2_slaving_center", "realized_tension_over_T"):
        assert o_se[k] == pytest.approx(o_dm[k], rel=1e-2), k
