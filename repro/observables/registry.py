"""The observable registry: one definition site for every number a claim may name.

Each ``Observable`` has a name (a column of the observation table), the states that compute it, a unit
and the paper's equation or figure.  ``repro.claims`` validates its claims against ``OBSERVABLE_NAMES``,
generated from this table, and ``tests/repro/test_observables.py`` checks that every registered name is
computed by its states' functions — so no claim can name an observable that nothing computes.
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["Observable", "OBSERVABLES", "OBSERVABLE_NAMES", "by_name", "names_for"]

_P, _B, _T, _W = "planar", "buckling", "tension_field", "wrinkled"
_IN = (_P, _T, _W)


@dataclass(frozen=True)
class Observable:
    name: str
    states: tuple[str, ...]
    unit: str
    source: str
    doc: str


def _o(name: str, states: tuple[str, ...], unit: str, source: str, doc: str) -> Observable:
    return Observable(name=name, states=states, unit=unit, source=source, doc=doc)


OBSERVABLES: tuple[Observable, ...] = (
    # ---- in-plane stress profiles (planar, tension field, wrinkled) ---------------------------------
    _o("x_star_mid", _IN, "W", "§III; Fig. 4",
       "distance from the clamp where σ_yy(s, 0) changes sign (TFT: taut-zone end)"),
    _o("x_max_mid", _IN, "W", "§III bullet 1",
       "distance from the clamp of the maximal compression on the midline"),
    _o("peak_compression_mid", _IN, "T", "§III bullet 1", "max_s(−σ_yy(s, 0))/T"),
    _o("d_mid", _IN, "W", "Fig. 3C", "|x_max − x*| on the midline"),
    _o("x_star_avg", _IN, "W", "Fig. 3B caption", "sign change of the width-averaged ⟨σ_yy⟩_y(s)"),
    _o("x_max_avg", _IN, "W", "Fig. 3B caption", "location of the maximal width-averaged compression"),
    _o("peak_compression_avg", _IN, "T", "Fig. 3B caption", "max_s(−⟨σ_yy⟩_y(s))/T"),
    _o("d_avg", _IN, "W", "Fig. 3C", "|x_max − x*| of the width average"),
    _o("delta_center", _IN, "W", "Eq. 10", "Δ̃(0) = u_y(0, −½) − u_y(0, ½)"),
    _o("delta_center_over_T", _IN, "1", "Fig. 6D", "Δ̃(0)/T̃"),
    _o("delta_center_over_nuT", _IN, "1", "Fig. 6D caption", "Δ̃(0)/(νT̃)"),
    _o("phi2_slaving_center", _IN, "1", "Eq. 11", "Δ̃(0) − νT̃"),
    _o("U", _IN, "Y W²", "Eq. 1–2", "the enthalpy E − Work"),
    _o("U_over_T2", _IN, "Y W²", "§II.A", "U/T̃²"),
    _o("realized_tension_over_T", _IN, "1", "Fig. 1", "mean σ_xx over the clamp / T"),
    _o("min_principal_over_T", _IN, "1", "Eq. 8", "smallest principal stress over the sheet / T"),
    _o("taut_fraction", _IN, "1", "Eq. 6", "area fraction with both principal stresses > 0"),
    _o("wrinkled_fraction", _IN, "1", "Eq. 6", "area fraction with one principal stress > 0"),
    _o("slack_fraction", _IN, "1", "Eq. 6", "area fraction with no positive principal stress"),
    _o("U_plane", (_T, _W), "Y W²", "Eq. 7", "the planar state's U on the solve's own mesh"),
    _o("energy_gain", (_T, _W), "Y W²", "Eq. 7; Fig. 5A", "U_plane − U on the solve's own mesh"),
    # ---- tension field ------------------------------------------------------------------------------
    _o("phi2_foot_exponent", (_T,), "1", "§II.C; §V.B",
       "exponent of Φ²_TFT against the distance from the zone end"),
    _o("phiprime2_exponent", (_T,), "1", "§II.C; Eq. 16",
       "exponent of Φ′² against the distance from the zone end"),
    _o("phi2_direct_center", (_T,), "1", "Eq. 9",
       "Φ²(0) measured directly by the solver (Solution.confinement)"),
    _o("phi2_center", (_T, _W), "1", "Eq. 9; Fig. 6C",
       "Φ²(0): TFT from the solver's confinement, wrinkled from ζ"),
    _o("phi_center", (_T,), "1", "Eq. 13", "Φ_TFT(0) = √Φ²(0)"),
    _o("slaving_mismatch", (_T,), "1", "Eq. 11", "(Φ²_direct − Φ²_slaving)/Φ²_slaving at the centre"),
    _o("strain_gap_over_nuT", (_T,), "1", "Eq. 12",
       "(Δ̃ − Φ²)/(νT̃) at the centre: 0 for CM, 1 for the paper"),
    _o("energy_gain_fraction", (_T,), "1", "Eq. 7", "(U_plane − U)/|U_plane|"),
    # ---- buckling -------------------------------------------------------------------------------------
    _o("eps_c", (_B,), "1", "Eq. 5", "the threshold ε_c (largest ε-eigenvalue)"),
    _o("eps_c2", (_B,), "1", "Eq. 5", "the second ε-eigenvalue"),
    _o("mode_gap", (_B,), "1", "Part I", "1 − ε₂/ε_c"),
    _o("t_over_W_c", (_B,), "1", "Fig. 9B", "threshold thickness √(12(1−ν²) ε_c T̃)"),
    _o("mode_peak_distance", (_B,), "W", "Fig. 9", "distance of the mode's peak from the clamp"),
    _o("mode_wavelength", (_B,), "W", "§I; Fig. 9",
       "2|y⁺ − y⁻|, zero crossings of ζ(x_peak, y) around the peak"),
    _o("mode_half_wavelength", (_B,), "W", "§I; Fig. 9", "|y⁺ − y⁻| around the peak"),
    _o("mode_wavelength_spectral", (_B,), "W", "§I; Fig. 9", "dominant period of ζ(x_peak, y)"),
    _o("mode_in_compressed_fraction", (_B,), "1", "§I; Fig. 9",
       "fraction of ∫ζ² inside the planar compressed zones"),
    # ---- wrinkled -------------------------------------------------------------------------------------
    _o("wrinkle_wavelength", (_W,), "W", "§V; Fig. 8",
       "λ = |y⁺ − y⁻| at x = 0 around the crest nearest the centre"),
    _o("wrinkle_wavelength_spectral", (_W,), "W", "§V; Fig. 8", "half the dominant period of ζ(0, y)"),
    _o("wrinkle_amplitude", (_W,), "W", "§V.A; Fig. 7",
       "A = |ζ| at that crest (ζ(0, 0) for an even pattern)"),
    _o("wrinkle_count", (_W,), "1", "§V", "zero crossings of ζ(0, y) inside the wrinkled band"),
    _o("amplitude_ratio", (_W,), "1", "Eq. 13; Fig. 7C", "A/λ at the centre"),
    _o("wrinkle_half_width_fraction", (_W,), "1", "Fig. 7B",
       "transverse extent of |ζ(0, y)| > 10 % of its max, / W"),
    _o("wrinkle_length_fraction", (_W,), "1", "§I; Fig. 9",
       "wrinkled fraction of the length between the taut zones"),
    _o("residual_stress_center_over_T", (_W,), "1", "Eq. 15", "⟨σ_yy⟩_y(0)/T"),
    _o("residual_stress_times_lambda2_over_B", (_W,), "1", "Eq. 15", "−σ_res λ²/B"),
    _o("rows_per_wavelength", (_W,), "1", "App. A", "mesh rows per full period 2λ at the centre, 2λ/h"),
)

OBSERVABLE_NAMES: frozenset[str] = frozenset(o.name for o in OBSERVABLES)

#: Profiles (named arrays over s = distance from the clamp, stored with every row) that a claim may
#: compare across scenes (``combine="profile_deviation"``).
PROFILES: frozenset[str] = frozenset({"sigma_yy_mid", "sigma_yy_avg", "delta"})


def by_name(name: str) -> Observable:
    for o in OBSERVABLES:
        if o.name == name:
            return o
    raise KeyError(f"no observable {name!r} in repro.observables.registry")


def names_for(state: str) -> frozenset[str]:
    """Names a state's observable function must compute."""
    return frozenset(o.name for o in OBSERVABLES if state in o.states)


if len(OBSERVABLE_NAMES) != len(OBSERVABLES):
    raise ValueError("duplicate observable name in the registry")
