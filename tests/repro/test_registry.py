"""The registry validates itself, and its validation rejects each kind of bad entry."""

import dataclasses

import pytest

from repro.claims import CLAIMS, validate
from repro.scenes import SCENE_SETS

CATALOGUE_IDS = {
    "plane_compression_peak", "plane_poisson_contraction", "plane_linear_in_load", "threshold_eps_c",
    "threshold_length_independent", "threshold_tension_scaling", "threshold_wavelength",
    "threshold_mode_localized", "tft_compression_free", "tft_slaving", "tft_contraction_exceeds_poisson",
    "tft_contraction_exponent", "tft_energy_below_plane", "tft_taut_zone_shorter", "tft_mesh_converged",
    "tft_sqrt_foot", "tft_ktens_log_divergence", "wrinkle_compression_collapse",
    "wrinkle_compression_below_plane", "wrinkle_compressed_extent", "wrinkle_xstar_convergence",
    "wrinkle_energy_gain_finite", "wrinkle_subdominant_energy", "wrinkle_confinement_convergence",
    "wrinkle_contraction_convergence", "wrinkle_stress_to_tft", "wrinkle_amplitude_ratio_eps_independent",
    "wrinkle_amplitude_ratio_vs_tft", "wrinkle_half_width", "wrinkle_whole_length", "wrinkle_wavelength_eps",
    "wrinkle_wavelength_tension_independent", "wrinkle_residual_stress_bending", "cm_wavelength_length",
    "cm_amplitude", "cm_inextensibility", "phase_diagram",
}


def test_every_catalogue_row_is_an_entry():
    assert {c.id for c in CLAIMS} == CATALOGUE_IDS


def test_entries_are_complete():
    for c in CLAIMS:
        assert c.source and c.statement and c.tolerance_why and c.needs and c.solvers


base = CLAIMS[0]


@pytest.mark.parametrize("change,match", [
    (dict(id="plane_compression_peak"), "duplicate"),
    (dict(id="fem_thing"), "solver's name"),
    (dict(scenes="nope"), "unknown scene set"),
    (dict(observable="nope"), "unknown observable"),
    (dict(fit="nope"), "fit must be"),
    (dict(scenes="plane_T_sweep"), "single scene"),
    (dict(fit="power_law"), "≥ 3 sweep points"),
    (dict(tolerance_why=""), "justification"),
    (dict(needs=("tension_field",)), "needs"),
    (dict(reference="planar"), "combine"),
    (dict(reference="plane", combine="ratio"), "reference must be a state"),
    (dict(combine="difference", reference="tension_field"), "among its needs"),
    (dict(point="middle"), "point must be"),
])
def test_validation_rejects(change, match):
    bad = dataclasses.replace(base, **{"id": "new_claim", **change})
    with pytest.raises(ValueError, match=match):
        validate(CLAIMS + (bad,))


def test_scene_sets_expand_to_valid_scenes():
    for s in SCENE_SETS.values():
        assert len(s.scenes()) == (len(s.values) or 1)
        for tier in ("ci", "standard", "paper"):
            assert len(s.scenes(tier)) == (len(s.values_for(tier)) or 1)


def test_near_threshold_ci_sweeps_are_marked_outside_the_domain():
    """The ci tier's wrinkled sweeps (ε/ε_c ≥ 0.1) are outside 0 < ε ≪ ε_c: marked, so a PASS/FAIL there is
    INCONCLUSIVE; the paper's range (standard, paper) is not marked."""
    for c in CLAIMS:
        ss = SCENE_SETS[c.scenes]
        marked = dict(ss.outside_domain)
        if ss.state == "wrinkled":
            assert "ci" in marked and "standard" not in marked and "paper" not in marked, c.id
            assert max(s.eps for s in ss.scenes("ci")) > 0.05e-6
            assert max(s.eps for s in ss.scenes("standard")) < 0.05e-6
        else:
            assert not marked, c.id
