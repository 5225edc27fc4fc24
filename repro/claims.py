"""The claims registry: every scaling law, figure and assertion checked, as frozen records of literals.

One ``Claim`` per row of ``shared/claims-catalogue.md``.  A claim names the scene set it needs
(``repro.scenes``), the observable (a column of the observation table, ``repro.observables``), how the
observable becomes one number (``fit``), the paper's value and our tolerance with a one-line reason.
Fits:
  * ``value``      — the observable at the single scene of the set, compared with ``paper_value``;
  * ``power_law``  — exponent p of observable ∝ x^p over the sweep (x: the sweep parameter, or ``x``);
  * ``spread``     — relative spread (max − min)/|mean| of the observable over the sweep (paper: 0);
  * ``greater`` / ``less`` — the observable (or the ``combine`` of it with the ``reference`` set)
    against the bound ``paper_value``; over a sweep, its least favourable point (min / max);
  * ``mesh_variation`` — the largest relative change of ``observables`` between the three meshes of
    the resolution ladder (ρ₀, 4ρ₀, 16ρ₀; App. A).
``combine`` relates the observable on ``scenes`` (a) to the same observable on ``reference`` (b):
``ratio`` a/b, ``gain_fraction`` (b − a)/|b|.  ``refuted`` records a finding of ours that contradicts the
claim, for the solvers in ``refuted_by``: their tests are then strict xfails whose reason is that finding
(and turn red the day the finding no longer holds).  The registry validates itself on
import (``validate``).
"""

from __future__ import annotations

from dataclasses import dataclass, field

from repro.scenes import SCENE_SETS
from solvers.api import STATES

__all__ = ["Claim", "CLAIMS", "FITS", "COMBINES", "validate", "by_id", "OBSERVABLES"]

FITS = ("value", "power_law", "spread", "greater", "less", "mesh_variation")
COMBINES = ("", "ratio", "gain_fraction")

#: Observables the registry may name (columns written by repro.observables, or by a solver's scalars).
OBSERVABLES = frozenset({
    "x_star_mid", "x_max_mid", "peak_compression_mid", "d_mid", "x_star_avg", "x_max_avg",
    "peak_compression_avg", "d_avg", "delta_center", "delta_center_over_T", "delta_center_over_nuT",
    "phi2_slaving_center", "U", "U_over_T2", "realized_tension_over_T", "min_principal_over_T",
    "taut_fraction", "wrinkled_fraction", "slack_fraction", "phi2_foot_exponent", "phiprime2_exponent",
    "phi2_direct_center", "slaving_mismatch", "strain_gap_over_nuT", "energy_gain_fraction",
    "eps_c", "eps_c2", "mode_gap", "t_over_W_c", "mode_peak_distance", "mode_wavelength",
    "mode_wavelength_spectral", "mode_in_compressed_fraction", "mode_half_wavelength",
    # wrinkled state (not runnable yet)
    "wrinkle_wavelength", "wrinkle_amplitude", "amplitude_ratio", "amplitude_ratio_over_phi",
    "wrinkle_half_width_fraction", "wrinkle_length_fraction", "residual_stress_times_lambda2_over_B",
    "U_minus_U_tft", "x_star_minus_tft", "phi2_center_minus_tft", "delta_deviation_from_tft",
    "stress_deviation_from_tft", "energy_gain_over_tft_gain",
})


@dataclass(frozen=True)
class Claim:
    """One claim of the paper (or of Part I, or of the CM model it revisits)."""

    id: str
    source: str
    statement: str
    scenes: str
    observable: str
    fit: str
    paper_value: float
    tolerance: float
    tolerance_why: str
    needs: tuple[str, ...]
    solvers: tuple[str, ...] = ("fem", "dmesh")
    x: str = ""
    subset: tuple[float, float] = ()
    reference: str = ""
    combine: str = ""
    companions: tuple[str, ...] = ()
    observables: tuple[str, ...] = ()
    refuted: str = ""
    refuted_by: tuple[str, ...] = ()
    note: str = ""
    extra: dict = field(default_factory=dict, compare=False)


_W = ("wrinkled",)
_TFT = ("tension_field",)

CLAIMS: tuple[Claim, ...] = (
    # ---- Part I baselines: planar state and threshold ----------------------------------------------
    Claim("plane_compression_peak", "§III bullet 1; Fig. 3B; §VI.A",
          "The planar state's maximal transverse compression is ≈ 0.005 T, in a zone near each clamp "
          "(the text measures it on the midline; Fig. 3B's caption averages over the width).",
          "plane", "peak_compression_mid", "value", 0.005, 0.0005,
          "the paper quotes one significant figure (0.005 covers [0.0045, 0.0055])",
          ("planar",), companions=("peak_compression_avg",),
          refuted="the midline peak is ≈ 0.0075–0.0078 T in both solvers, 1.5× the paper's value; the width "
                  "average (≈ 0.004–0.0044 T) is the nearer one — so the paper's number is the width average of "
                  "Fig. 3B's caption, not the midline of §III's text — but it too rounds to 0.004, not 0.005",
          refuted_by=("fem", "dmesh")),
    Claim("plane_poisson_contraction", "Fig. 6D caption",
          "In the bulk the planar state contracts by the Poisson value: Δ̃_plane(0) = ν T̃.",
          "plane", "delta_center_over_nuT", "value", 1.0, 0.01,
          "the centre lies 4 W from the clamps, where Saint-Venant decay leaves ≪ 1 % of the clamp effect",
          ("planar",)),
    Claim("plane_linear_in_load", "§II.A; Fig. 6D",
          "σ/T, Δ̃/T̃ and U/T̃² of the planar state do not depend on T̃.",
          "plane_T_sweep", "peak_compression_mid", "spread", 0.0, 1e-3,
          "linear (Hookean, small-strain) planar theory: exact; 1e-3 is the resolution of the paper's plots",
          ("planar",), companions=("delta_center_over_T", "U_over_T2", "x_star_mid"),
          refuted="exact in small-strain elasticity (fem), but not in the Green–Lagrange sheet the paper simulated "
                  "(dmesh, Surface Evolver's linear_elastic): between T̃ = 1e-4 and 1e-2 the peak compression "
                  "σ_yy/T changes by ≈ 6 %, an O(T̃) geometric effect with a large coefficient",
          refuted_by=("dmesh",)),
    Claim("threshold_eps_c", "Eq. 5",
          "The planar state loses stability at ε_c ≈ 1e-6 (L̃ = 8, ν = 0.4).",
          "buckling", "eps_c", "value", 1e-6, 0.5e-6,
          "the paper quotes one significant figure (≈ 1e-6): we accept [0.5, 1.5]·1e-6",
          ("buckling",)),
    Claim("threshold_length_independent", "§II.A",
          "ε_c is independent of L̃ for L̃ ≳ 4.",
          "buckling_L_sweep", "eps_c", "spread", 0.0, 0.05,
          "'independent' read as within 5 % over L̃ ∈ [4, 16]; the paper shows no curve",
          ("buckling",), subset=(4.0, 16.0),
          refuted="ε_c at L̃ = 4 lies ≈ 12 % above the long-sheet value in both solvers; ε_c is independent of L̃ "
                  "within ≈ 1 % only from L̃ ≈ 6 on (L̃ = 6–16)",
          refuted_by=("fem", "dmesh")),
    Claim("threshold_tension_scaling", "§I; Fig. 9B",
          "The threshold tension scales as T̃_c ∝ (t/W)².",
          "buckling_T_sweep", "T", "power_law", 2.0, 0.05,
          "a scaling law stated exactly; 0.05 allows for the O(T̃) geometric nonlinearity of the prestress",
          ("buckling",), x="t_over_W_c"),
    Claim("threshold_wavelength", "§I; §II.A; Fig. 9",
          "The buckling mode has transverse wavelength λ_c ≈ W/3 (independent of t and L).",
          "buckling", "mode_wavelength", "value", 1.0 / 3.0, 0.05,
          "'≈ W/3' read as ±15 %; λ = 2|y⁺ − y⁻|, the zero crossings of ζ(x_peak, y) around its peak",
          ("buckling",), companions=("mode_wavelength_spectral", "mode_half_wavelength"),
          refuted="the threshold mode's transverse period is ≈ 0.15 W (≈ W/7) in both solvers, by zero crossings and "
                  "by its spectrum (half-period |y⁺ − y⁻| ≈ 0.075 W); W/3 matches neither reading",
          refuted_by=("fem", "dmesh")),
    Claim("threshold_mode_localized", "§I; Fig. 9",
          "The buckling mode lives in the transversely compressed zones of the planar state.",
          "buckling", "mode_in_compressed_fraction", "greater", 0.9, 0.0,
          "'lives in' read as ≥ 90 % of ∫ζ² inside the zones where −σ_yy(s,0) ≥ 10 % of its peak",
          ("buckling", "planar"),
          refuted="≈ 83 % of ∫ζ² lies inside the compressed zones, which cover ≈ 38 % of the L̃ = 8 sheet: the mode is "
                  "concentrated there (≈ 2×) but its tail reaches ≈ 1 W beyond them — short of our 90 % reading",
          refuted_by=("fem", "dmesh")),
    Claim("phase_diagram", "Fig. 9 (caption's ε^(1/2) is a typo for ε^(1/4))",
          "The threshold is a vertical line ε = ε_c in the (ε⁻¹, T̃) plane: ε_c does not depend on T̃ "
          "(planar above it; localized λ ≈ W/3 just below — threshold_wavelength; whole-length "
          "λ ∝ ε^(1/4) far below — wrinkle_wavelength_eps, wrinkle_whole_length).",
          "buckling_T_sweep", "eps_c", "spread", 0.0, 0.02,
          "a vertical line read as ε_c constant within 2 % over T̃ ∈ [1e-4, 1e-2]",
          ("buckling",),
          refuted="vertical in small-strain elasticity (fem; and dmesh's T̃ → 0 limit agrees), but in the "
                  "Green–Lagrange sheet the paper simulated ε_c moves by ≈ 8 % between T̃ = 1e-4 and 1e-2",
          refuted_by=("dmesh",)),
    # ---- Tension field theory (ε = 0) --------------------------------------------------------------
    Claim("tft_compression_free", "§II.B; Eq. 8",
          "The TFT principal stresses are non-negative everywhere.",
          "tft", "min_principal_over_T", "greater", -5e-4, 0.0,
          "compression below a tenth of the planar peak (0.005 T) counts as none",
          _TFT),
    Claim("tft_slaving", "Eq. 11; Fig. 6A,B",
          "Φ²_TFT(x) = Δ̃_TFT(x) − ν T̃: the directly measured confinement equals the slaving value.",
          "tft", "slaving_mismatch", "value", 0.0, 0.05,
          "the paper's Fig. 6A,B curves coincide to the eye, i.e. within a few per cent",
          _TFT),
    Claim("tft_contraction_exceeds_poisson", "§II.C; §IV",
          "The TFT sheet contracts more than the Poisson value: Δ̃_TFT(0) > ν T̃.",
          "tft", "delta_center_over_nuT", "greater", 1.0, 0.0,
          "a strict inequality; decided by the uncertainty interval alone",
          _TFT),
    Claim("tft_contraction_exponent", "§IV; Fig. 6D; §VI.B",
          "Δ̃_TFT(0) ∝ T̃^(4/5) (paper: exponent 0.8).",
          "tft_T_sweep", "delta_center", "power_law", 0.8, 0.05,
          "the paper gives the exponent to one decimal (0.8)",
          _TFT,
          refuted="the small-strain relaxed sheet (fem) is positively homogeneous, σ ∝ T̃ and u ∝ T̃, so its exponent is "
                  "exactly 1; a sub-linear exponent can only come from the geometric nonlinearity of the 3D "
                  "Green–Lagrange sheet (dmesh: 0.85, 0.81, 0.79 on ci 0, +1, +2 — falling through 4/5 under refinement, "
                  "not converged)",
          refuted_by=("fem",)),
    Claim("tft_energy_below_plane", "Eq. 7; Fig. 5; §VI.A",
          "U_TFT < U_plane, by a small fraction: (U_plane − U_TFT)/|U_plane| > 0.",
          "tft", "energy_gain_fraction", "greater", 0.0, 0.0,
          "a strict inequality; the fraction itself is reported",
          _TFT,
          note="U_plane is the planar (Hookean) state on the tension-field solve's own mesh, which each solver "
               "returns: w_relaxed ≤ w_Hooke on one admissible set is then a theorem of the discrete problem, and "
               "the two energies' discretization errors largely cancel in the difference"),
    Claim("tft_taut_zone_shorter", "Fig. 4",
          "The TFT taut zone is shorter than the planar one: x*_TFT / x*_plane < 1.",
          "tft", "x_star_mid", "less", 1.0, 0.0,
          "a strict inequality",
          ("tension_field", "planar"), reference="plane", combine="ratio"),
    Claim("tft_mesh_converged", "App. A; Fig. 10",
          "Δ̃_TFT(0), U_TFT and x*_TFT vary ≲ 1e-3 between mesh densities ρ₀, 4ρ₀, 16ρ₀.",
          "tft", "", "mesh_variation", 0.0, 1e-3,
          "the paper's own criterion (App. A)",
          _TFT, observables=("delta_center", "U", "x_star_mid"),
          refuted="U_TFT and x*_TFT converge (fem), but Δ̃_TFT(0) drifts by ≈ 9 % (fem, ci −2…0) and ≈ 13 % (dmesh, "
                  "ci 0…+2) across a 16× range of densities, far above 1e-3",
          refuted_by=("fem", "dmesh")),
    Claim("tft_sqrt_foot", "§II.C; §V.B",
          "Φ²_TFT grows linearly with the distance from the end of the wrinkled zone (Φ ∝ √).",
          "tft", "phi2_foot_exponent", "value", 1.0, 0.2,
          "a local exponent over 0.02–0.3 W from the zone end, with ~10 % window sensitivity",
          _TFT),
    Claim("tft_ktens_log_divergence", "§II.C; §V.B",
          "∫Φ′² in K̄_tens (Eq. 16) diverges logarithmically at the zone's end: Φ′² ∝ (distance)⁻¹.",
          "tft", "phiprime2_exponent", "value", -1.0, 0.2,
          "log divergence ⇔ Φ′² exponent −1; same window as tft_sqrt_foot",
          _TFT),
    # ---- Wrinkled state (0 < ε ≪ ε_c) --------------------------------------------------------------
    Claim("wrinkle_compression_collapse", "Fig. 3B",
          "The maximal transverse compression vanishes as ε^(1/4) (midline and width average).",
          "wrinkle_eps_sweep", "peak_compression_avg", "power_law", 0.25, 0.05,
          "an exponent read off a log–log plot over one decade", _W,
          companions=("peak_compression_mid",)),
    Claim("wrinkle_compression_below_plane", "Fig. 3A",
          "The wrinkled state's maximal compression is far below the planar 0.005 T.",
          "wrinkle_eps_sweep", "peak_compression_mid", "less", 0.0025, 0.0,
          "'far below' read as below half the planar value", _W),
    Claim("wrinkle_compressed_extent", "Fig. 3C",
          "The compressed zone's extent d ∝ ε^(1/9), and d < d_plane.",
          "wrinkle_eps_sweep", "d_mid", "power_law", 1.0 / 9.0, 0.03,
          "an exponent read off a log–log plot over one decade", _W),
    Claim("wrinkle_xstar_convergence", "Fig. 4",
          "x*(ε) − x*_TFT ∝ ε^(1/3), with x*(ε) < x*_plane.",
          "wrinkle_eps_sweep", "x_star_minus_tft", "power_law", 1.0 / 3.0, 0.05,
          "an exponent read off the inset of Fig. 4", ("wrinkled", "tension_field")),
    Claim("wrinkle_energy_gain_finite", "Fig. 5A",
          "U_plane − U(ε) → U_plane − U_TFT > 0 as ε → 0.",
          "wrinkle_eps_sweep", "energy_gain_over_tft_gain", "value", 1.0, 0.1,
          "the gain at the smallest ε within 10 % of the TFT gain", ("wrinkled", "tension_field", "planar"),
          subset=(0.0, 1e-9)),
    Claim("wrinkle_subdominant_energy", "Fig. 5B; §III",
          "U(ε) − U_TFT ∝ ε^(1/3) (heuristic: 13/36).",
          "wrinkle_eps_sweep", "U_minus_U_tft", "power_law", 1.0 / 3.0, 0.05,
          "an exponent read off Fig. 5B; 13/36 − 1/3 = 0.028 lies inside", ("wrinkled", "tension_field")),
    Claim("wrinkle_confinement_convergence", "Fig. 6C",
          "Φ²(0; ε) − Φ²_TFT(0) ∝ ε^(1/2).",
          "wrinkle_eps_sweep", "phi2_center_minus_tft", "power_law", 0.5, 0.1,
          "an exponent read off the inset of Fig. 6C", ("wrinkled", "tension_field")),
    Claim("wrinkle_contraction_convergence", "Fig. 6B; Eq. 12",
          "Δ̃(x; ε) → Δ̃_TFT(x) as ε → 0.",
          "wrinkle_eps_sweep", "delta_deviation_from_tft", "power_law", 0.5, 0.25,
          "convergence means a positive exponent; the paper suggests ≈ 1/2", ("wrinkled", "tension_field")),
    Claim("wrinkle_stress_to_tft", "Eq. 8",
          "σ_ij(ε) → σ_ij^TFT as ε → 0.",
          "wrinkle_eps_sweep", "stress_deviation_from_tft", "power_law", 0.25, 0.2,
          "convergence means a positive exponent β (Eq. 8)", ("wrinkled", "tension_field")),
    Claim("wrinkle_amplitude_ratio_eps_independent", "Fig. 7C",
          "A/λ at the centre does not depend on ε.",
          "wrinkle_eps_sweep", "amplitude_ratio", "spread", 0.0, 0.1,
          "'not affected' read as within 10 % over the sweep", _W),
    Claim("wrinkle_amplitude_ratio_vs_tft", "Eq. 13; Fig. 7D",
          "(A/λ)/Φ_TFT(0) is constant in T̃ (the paper observes ∝ T̃^0.06).",
          "wrinkle_T_sweep", "amplitude_ratio_over_phi", "power_law", 0.0, 0.1,
          "constant ⇔ exponent 0; the paper's 0.06 lies inside", ("wrinkled", "tension_field")),
    Claim("wrinkle_half_width", "Fig. 7B; §V.A",
          "Wrinkles are confined to the central half of the width.",
          "wrinkle_eps_sweep", "wrinkle_half_width_fraction", "value", 0.5, 0.1,
          "the transverse extent of |ζ| > 10 % of its maximum, as a fraction of W, at the smallest ε", _W,
          subset=(0.0, 1e-9)),
    Claim("wrinkle_whole_length", "§I; Fig. 9",
          "Wrinkles fill the sheet between the taut zones, unlike the localized buckling mode.",
          "wrinkle_eps_sweep", "wrinkle_length_fraction", "greater", 0.8, 0.0,
          "≥ 80 % of the length between the taut zones wrinkled", _W),
    Claim("wrinkle_wavelength_eps", "Fig. 8A",
          "λ ∝ ε^(1/4).",
          "wrinkle_eps_sweep", "wrinkle_wavelength", "power_law", 0.25, 0.03,
          "the paper reports 'excellent agreement' with 1/4", _W),
    Claim("wrinkle_wavelength_tension_independent", "Fig. 8B",
          "λ ε^(−1/4) does not depend on T̃.",
          "wrinkle_T_sweep", "wrinkle_wavelength", "spread", 0.0, 0.1,
          "'nearly constant' read as within 10 %", _W),
    Claim("wrinkle_residual_stress_bending", "Eq. 15",
          "The residual compression scales as σ_res ∝ −B/λ².",
          "wrinkle_eps_sweep", "residual_stress_times_lambda2_over_B", "spread", 0.0, 0.2,
          "a scaling relation: σ_res λ²/B constant within 20 %", _W),
    # ---- Cerda–Mahadevan model and the paper's open questions -------------------------------------
    Claim("cm_wavelength_length", "Eq. 1a, 17–19; §V.C",
          "λ/W ∝ ε^(1/4) L̃^(1/2) (CM; scenario A) versus L̃^(1/4) (scenario B).",
          "wrinkle_L_sweep", "wrinkle_wavelength", "power_law", 0.5, 0.1,
          "CM's exponent 1/2; an exponent near 1/4 supports scenario B instead", _W),
    Claim("cm_amplitude", "Eq. 1b; §V.A",
          "CM's amplitude A ∝ √(ν T̃) λ: A/λ ∝ T̃^(1/2).",
          "wrinkle_T_sweep", "amplitude_ratio", "power_law", 0.5, 0.05,
          "CM's exponent; the paper predicts A/λ ∝ Φ_TFT(0) instead", _W),
    Claim("cm_inextensibility", "Eq. 12; §II.C",
          "CM's transverse inextensibility Φ² = Δ̃ (no transverse strain), against the paper's "
          "Φ² = Δ̃ − ν T̃: (Δ̃ − Φ²)/(ν T̃) is 0 for CM and 1 for the paper.",
          "tft", "strain_gap_over_nuT", "value", 0.0, 0.1,
          "CM's value 0; a value near 1 refutes CM in favour of the paper's Eq. 11",
          _TFT,
          refuted="(Δ̃ − Φ²)/(νT̃) ≈ 1, not 0: the TFT sheet keeps its Poisson strain −νT̃ and wrinkles waste only "
                  "the excess contraction — CM's inextensibility is refuted, the paper's Eq. 11 confirmed",
          refuted_by=("fem", "dmesh")),
)


def validate(claims: tuple[Claim, ...]) -> None:
    """Unique ids (no solver name inside), known scene sets, observables, fits, states; ≥ 3 sweep
    points for fitted claims."""
    seen: set[str] = set()
    for c in claims:
        where = f"claim {c.id!r}"
        if c.id in seen:
            raise ValueError(f"{where}: duplicate id")
        seen.add(c.id)
        if any(s in c.id for s in ("fem", "dmesh")):
            raise ValueError(f"{where}: an id must not contain a solver's name (pytest -k matches substrings)")
        if c.scenes not in SCENE_SETS:
            raise ValueError(f"{where}: unknown scene set {c.scenes!r}")
        if c.reference and c.reference not in SCENE_SETS:
            raise ValueError(f"{where}: unknown reference scene set {c.reference!r}")
        if c.fit not in FITS:
            raise ValueError(f"{where}: fit must be one of {FITS}, got {c.fit!r}")
        if c.combine not in COMBINES or bool(c.combine) != bool(c.reference):
            raise ValueError(f"{where}: combine {c.combine!r} needs a reference scene set and vice versa")
        for name in (c.observable, c.x, *c.companions, *c.observables):
            if name and name not in OBSERVABLES and name not in SCENE_SETS[c.scenes].base.__dataclass_fields__:
                raise ValueError(f"{where}: unknown observable {name!r}")
        if c.fit == "mesh_variation" and not c.observables:
            raise ValueError(f"{where}: mesh_variation needs observables")
        if c.fit != "mesh_variation" and not c.observable:
            raise ValueError(f"{where}: needs an observable")
        if not set(c.needs) <= set(STATES) or SCENE_SETS[c.scenes].state not in c.needs:
            raise ValueError(f"{where}: needs {c.needs} must be states and include its scenes' state")
        n = len(_points(c))
        if c.fit in ("power_law", "spread") and n < 3:
            raise ValueError(f"{where}: a {c.fit} fit needs ≥ 3 sweep points, the scene set has {n}")
        if c.fit in ("value", "mesh_variation") and n != 1:
            raise ValueError(f"{where}: a {c.fit} claim needs a single scene, the set has {n}")
        if not (c.tolerance >= 0 and c.tolerance_why and c.source and c.statement):
            raise ValueError(f"{where}: tolerance ≥ 0 with a justification, source and statement are required")
        if bool(c.refuted) != bool(c.refuted_by) or not set(c.refuted_by) <= set(c.solvers):
            raise ValueError(f"{where}: a refutation needs both the finding and the solvers it holds for")
        if not set(c.solvers) <= {"fem", "dmesh"}:
            raise ValueError(f"{where}: unknown solver in {c.solvers}")


def _points(c: Claim) -> tuple:
    ss = SCENE_SETS[c.scenes]
    scenes = ss.scenes()
    if c.subset:
        lo, hi = c.subset
        scenes = tuple(s for s in scenes if lo <= getattr(s, ss.parameter) <= hi)
    return scenes


def scenes_of(c: Claim) -> tuple:
    """The scenes of a claim's sweep (restricted to ``subset``)."""
    return _points(c)


def by_id(claim_id: str) -> Claim:
    for c in CLAIMS:
        if c.id == claim_id:
            return c
    raise KeyError(f"no claim {claim_id!r}; see `python -m repro list`")


validate(CLAIMS)
