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
``reference`` names a state: the claim's scenes are solved in that state too (ε = 0 for planar and
tension field), on the same meshes, and ``combine`` relates the observable on the scenes (a) to
``reference_observable`` (default: the same) on the reference (b): ``ratio`` a/b, ``gain_fraction``
(b − a)/|b|, ``difference`` a − b, ``abs_difference`` |a − b|, ``profile_deviation`` max_s |a(s) − b(s)|
of a stored profile (``repro.observables.PROFILES``).  ``subset`` restricts the sweep to a parameter
range, ``point`` to its ``smallest`` or ``largest`` value.  ``refuted`` records a finding of ours that contradicts the
claim, for the solvers in ``refuted_by``: their tests are then strict xfails whose reason is that finding
(and turn red the day the finding no longer holds).  The registry validates itself on
import (``validate``).
"""

from __future__ import annotations

from dataclasses import dataclass

from repro.observables.registry import OBSERVABLE_NAMES, PROFILES
from repro.scenes import SCENE_SETS
from solvers import SOLVER_NAMES
from solvers.api import STATES, TIERS

__all__ = ["Claim", "CLAIMS", "FITS", "COMBINES", "validate", "by_id", "OBSERVABLES"]

FITS = ("value", "power_law", "spread", "greater", "less", "mesh_variation")
COMBINES = ("", "ratio", "gain_fraction", "difference", "abs_difference", "profile_deviation")
POINTS = ("", "smallest", "largest")

#: Names a claim may use: the observable registry (``repro.observables.registry``), generated there.
OBSERVABLES = OBSERVABLE_NAMES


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
    solvers: tuple[str, ...] = SOLVER_NAMES
    x: str = ""
    subset: tuple[float, ...] = ()
    point: str = ""
    reference: str = ""
    reference_observable: str = ""
    combine: str = ""
    companions: tuple[str, ...] = ()
    observables: tuple[str, ...] = ()
    refuted: str = ""
    refuted_by: tuple[str, ...] = ()
    note: str = ""


_W = ("wrinkled",)
_TFT = ("tension_field",)

CLAIMS: tuple[Claim, ...] = (
    # ---- Part I baselines: planar state ------------------------------------------------------------------
    Claim(
        id='plane_compression_peak',
        source='§III bullet 1; Fig. 3B; §VI.A',
        statement=("The planar state's maximal transverse compression is ≈ 0.005 T, in a zone near each "
                   "clamp (the text measures it on the midline; Fig. 3B's caption averages over the width)."),
        scenes='plane',
        observable='peak_compression_mid',
        fit='value',
        paper_value=0.005,
        tolerance=0.0005,
        tolerance_why='the paper quotes one significant figure (0.005 covers [0.0045, 0.0055])',
        needs=('planar',),
        companions=('peak_compression_avg',),
        refuted=("the midline peak is ≈ 0.0075–0.0078 T in both solvers, 1.5× the paper's value; the width "
                 "average (≈ 0.004–0.0044 T) is the nearer one — so the paper's number is the width average"
                 " of Fig. 3B's caption, not the midline of §III's text — but it too rounds to 0.004, not "
                 '0.005'),
        refuted_by=('fem', 'dmesh'),
    ),
    Claim(
        id='plane_poisson_contraction',
        source='Fig. 6D caption',
        statement='In the bulk the planar state contracts by the Poisson value: Δ̃_plane(0) = ν T̃.',
        scenes='plane',
        observable='delta_center_over_nuT',
        fit='value',
        paper_value=1.0,
        tolerance=0.01,
        tolerance_why=('the centre lies 4 W from the clamps, where Saint-Venant decay leaves ≪ 1 % of the '
                       'clamp effect'),
        needs=('planar',),
    ),
    Claim(
        id='plane_linear_in_load',
        source='§II.A; Fig. 6D',
        statement='σ/T, Δ̃/T̃ and U/T̃² of the planar state do not depend on T̃.',
        scenes='plane_T_sweep',
        observable='peak_compression_mid',
        fit='spread',
        paper_value=0.0,
        tolerance=0.001,
        tolerance_why=('linear (Hookean, small-strain) planar theory: exact; 1e-3 is the resolution of the '
                       "paper's plots"),
        needs=('planar',),
        companions=('delta_center_over_T', 'U_over_T2', 'x_star_mid'),
        refuted=('exact in small-strain elasticity (fem), but not in the Green–Lagrange sheet the paper '
                 "simulated (dmesh, Surface Evolver's linear_elastic): between T̃ = 1e-4 and 1e-2 the peak "
                 'compression σ_yy/T changes by ≈ 6 %, an O(T̃) geometric effect with a large coefficient'),
        refuted_by=('dmesh',),
    ),
    # ---- Part I baselines: threshold ---------------------------------------------------------------------
    Claim(
        id='threshold_eps_c',
        source='Eq. 5',
        statement='The planar state loses stability at ε_c ≈ 1e-6 (L̃ = 8, ν = 0.4).',
        scenes='buckling',
        observable='eps_c',
        fit='value',
        paper_value=1e-06,
        tolerance=5e-07,
        tolerance_why='the paper quotes one significant figure (≈ 1e-6): we accept [0.5, 1.5]·1e-6',
        needs=('buckling',),
    ),
    Claim(
        id='threshold_length_independent',
        source='§II.A',
        statement='ε_c is independent of L̃ for L̃ ≳ 4.',
        scenes='buckling_L_sweep',
        observable='eps_c',
        fit='spread',
        paper_value=0.0,
        tolerance=0.05,
        tolerance_why="'independent' read as within 5 % over L̃ ∈ [4, 16]; the paper shows no curve",
        needs=('buckling',),
        subset=(4.0, 16.0),
        refuted=('ε_c at L̃ = 4 lies ≈ 12 % above the long-sheet value in both solvers; ε_c is independent '
                 'of L̃ within ≈ 1 % only from L̃ ≈ 6 on (L̃ = 6–16)'),
        refuted_by=('fem', 'dmesh'),
    ),
    Claim(
        id='threshold_tension_scaling',
        source='§I; Fig. 9B',
        statement='The threshold tension scales as T̃_c ∝ (t/W)².',
        scenes='buckling_T_sweep',
        observable='T',
        fit='power_law',
        paper_value=2.0,
        tolerance=0.05,
        tolerance_why=('a scaling law stated exactly; 0.05 allows for the O(T̃) geometric nonlinearity of '
                       'the prestress'),
        needs=('buckling',),
        x='t_over_W_c',
    ),
    Claim(
        id='threshold_wavelength',
        source='§I; §II.A; Fig. 9',
        statement='The buckling mode has transverse wavelength λ_c ≈ W/3 (independent of t and L).',
        scenes='buckling',
        observable='mode_wavelength',
        fit='value',
        paper_value=0.3333333333333333,
        tolerance=0.05,
        tolerance_why=("'≈ W/3' read as ±15 %; λ = 2|y⁺ − y⁻|, the zero crossings of ζ(x_peak, y) around "
                       'its peak'),
        needs=('buckling',),
        companions=('mode_wavelength_spectral', 'mode_half_wavelength'),
        refuted=("the threshold mode's transverse period is ≈ 0.15 W (≈ W/7) in both solvers, by zero "
                 'crossings and by its spectrum (half-period |y⁺ − y⁻| ≈ 0.075 W); W/3 matches neither '
                 'reading'),
        refuted_by=('fem', 'dmesh'),
    ),
    Claim(
        id='threshold_mode_localized',
        source='§I; Fig. 9',
        statement=('The buckling mode lives in the transversely compressed zones of the planar state.'),
        scenes='buckling',
        observable='mode_in_compressed_fraction',
        fit='greater',
        paper_value=0.9,
        tolerance=0.0,
        tolerance_why=("'lives in' read as ≥ 90 % of ∫ζ² inside the zones where −σ_yy(s,0) ≥ 10 % of its "
                       'peak'),
        needs=('buckling', 'planar'),
        refuted=('≈ 83 % of ∫ζ² lies inside the compressed zones, which cover ≈ 38 % of the L̃ = 8 sheet: '
                 'the mode is concentrated there (≈ 2×) but its tail reaches ≈ 1 W beyond them — short of '
                 'our 90 % reading'),
        refuted_by=('fem', 'dmesh'),
    ),
    Claim(
        id='phase_diagram',
        source="Fig. 9 (caption's ε^(1/2) is a typo for ε^(1/4))",
        statement=('The threshold is a vertical line ε = ε_c in the (ε⁻¹, T̃) plane: ε_c does not depend on'
                   ' T̃ (planar above it; localized λ ≈ W/3 just below — threshold_wavelength; whole-length'
                   ' λ ∝ ε^(1/4) far below — wrinkle_wavelength_eps, wrinkle_whole_length).'),
        scenes='buckling_T_sweep',
        observable='eps_c',
        fit='spread',
        paper_value=0.0,
        tolerance=0.02,
        tolerance_why='a vertical line read as ε_c constant within 2 % over T̃ ∈ [1e-4, 1e-2]',
        needs=('buckling',),
        refuted=("vertical in small-strain elasticity (fem; and dmesh's T̃ → 0 limit agrees), but in the "
                 'Green–Lagrange sheet the paper simulated ε_c moves by ≈ 8 % between T̃ = 1e-4 and 1e-2'),
        refuted_by=('dmesh',),
    ),
    # ---- Tension field theory (ε = 0) --------------------------------------------------------------------
    Claim(
        id='tft_compression_free',
        source='§II.B; Eq. 8',
        statement='The TFT principal stresses are non-negative everywhere.',
        scenes='tft',
        observable='min_principal_over_T',
        fit='greater',
        paper_value=-0.0005,
        tolerance=0.0,
        tolerance_why='compression below a tenth of the planar peak (0.005 T) counts as none',
        needs=_TFT,
    ),
    Claim(
        id='tft_slaving',
        source='Eq. 11; Fig. 6A,B',
        statement=('Φ²_TFT(x) = Δ̃_TFT(x) − ν T̃: the directly measured confinement equals the slaving '
                   'value.'),
        scenes='tft',
        observable='slaving_mismatch',
        fit='value',
        paper_value=0.0,
        tolerance=0.05,
        tolerance_why="the paper's Fig. 6A,B curves coincide to the eye, i.e. within a few per cent",
        needs=_TFT,
    ),
    Claim(
        id='tft_contraction_exceeds_poisson',
        source='§II.C; §IV',
        statement='The TFT sheet contracts more than the Poisson value: Δ̃_TFT(0) > ν T̃.',
        scenes='tft',
        observable='delta_center_over_nuT',
        fit='greater',
        paper_value=1.0,
        tolerance=0.0,
        tolerance_why='a strict inequality; decided by the uncertainty interval alone',
        needs=_TFT,
    ),
    Claim(
        id='tft_contraction_exponent',
        source='§IV; Fig. 6D; §VI.B',
        statement='Δ̃_TFT(0) ∝ T̃^(4/5) (paper: exponent 0.8).',
        scenes='tft_T_sweep',
        observable='delta_center',
        fit='power_law',
        paper_value=0.8,
        tolerance=0.05,
        tolerance_why='the paper gives the exponent to one decimal (0.8)',
        needs=_TFT,
        refuted=('the small-strain relaxed sheet (fem) is positively homogeneous, σ ∝ T̃ and u ∝ T̃, so its'
                 ' exponent is exactly 1; a sub-linear exponent can only come from the geometric '
                 'nonlinearity of the 3D Green–Lagrange sheet (dmesh: 0.85, 0.81, 0.79 on ci 0, +1, +2 — '
                 'falling through 4/5 under refinement, not converged)'),
        refuted_by=('fem',),
    ),
    Claim(
        id='tft_energy_below_plane',
        source='Eq. 7; Fig. 5; §VI.A',
        statement='U_TFT < U_plane, by a small fraction: (U_plane − U_TFT)/|U_plane| > 0.',
        scenes='tft',
        observable='energy_gain_fraction',
        fit='greater',
        paper_value=0.0,
        tolerance=0.0,
        tolerance_why='a strict inequality; the fraction itself is reported',
        needs=_TFT,
        note=("U_plane is the planar (Hookean) state on the tension-field solve's own mesh, which each "
              'solver returns: w_relaxed ≤ w_Hooke on one admissible set is then a theorem of the discrete '
              "problem, and the two energies' discretization errors largely cancel in the difference"),
    ),
    Claim(
        id='tft_taut_zone_shorter',
        source='Fig. 4',
        statement='The TFT taut zone is shorter than the planar one: x*_TFT / x*_plane < 1.',
        scenes='tft',
        observable='x_star_mid',
        fit='less',
        paper_value=1.0,
        tolerance=0.0,
        tolerance_why='a strict inequality',
        needs=('tension_field', 'planar'),
        reference='planar',
        combine='ratio',
    ),
    Claim(
        id='tft_mesh_converged',
        source='App. A; Fig. 10',
        statement='Δ̃_TFT(0), U_TFT and x*_TFT vary ≲ 1e-3 between mesh densities ρ₀, 4ρ₀, 16ρ₀.',
        scenes='tft',
        observable='',
        fit='mesh_variation',
        paper_value=0.0,
        tolerance=0.001,
        tolerance_why="the paper's own criterion (App. A)",
        needs=_TFT,
        observables=('delta_center', 'U', 'x_star_mid'),
        refuted=('U_TFT and x*_TFT converge (fem), but Δ̃_TFT(0) drifts by ≈ 9 % (fem, ci −2…0) and ≈ 13 % '
                 '(dmesh, ci 0…+2) across a 16× range of densities, far above 1e-3'),
        refuted_by=('fem', 'dmesh'),
    ),
    Claim(
        id='tft_sqrt_foot',
        source='§II.C; §V.B',
        statement=('Φ²_TFT grows linearly with the distance from the end of the wrinkled zone (Φ ∝ √).'),
        scenes='tft',
        observable='phi2_foot_exponent',
        fit='value',
        paper_value=1.0,
        tolerance=0.2,
        tolerance_why=('a local exponent over 0.02–0.3 W from the zone end, with ~10 % window sensitivity'),
        needs=_TFT,
    ),
    Claim(
        id='tft_ktens_log_divergence',
        source='§II.C; §V.B',
        statement=("∫Φ′² in K̄_tens (Eq. 16) diverges logarithmically at the zone's end: Φ′² ∝ "
                   '(distance)⁻¹.'),
        scenes='tft',
        observable='phiprime2_exponent',
        fit='value',
        paper_value=-1.0,
        tolerance=0.2,
        tolerance_why='log divergence ⇔ Φ′² exponent −1; same window as tft_sqrt_foot',
        needs=_TFT,
    ),
    # ---- Wrinkled state (0 < ε ≪ ε_c) --------------------------------------------------------------------
    Claim(
        id='wrinkle_compression_collapse',
        source='Fig. 3B',
        statement=('The maximal transverse compression vanishes as ε^(1/4) (midline and width average).'),
        scenes='wrinkle_eps_sweep',
        observable='peak_compression_avg',
        fit='power_law',
        paper_value=0.25,
        tolerance=0.05,
        tolerance_why='an exponent read off a log–log plot over one decade',
        needs=_W,
        companions=('peak_compression_mid',),
    ),
    Claim(
        id='wrinkle_compression_below_plane',
        source='Fig. 3A',
        statement="The wrinkled state's maximal compression is far below the planar 0.005 T.",
        scenes='wrinkle_eps_sweep',
        observable='peak_compression_mid',
        fit='less',
        paper_value=0.0025,
        tolerance=0.0,
        tolerance_why="'far below' read as below half the planar value",
        needs=_W,
    ),
    Claim(
        id='wrinkle_compressed_extent',
        source='Fig. 3C',
        statement="The compressed zone's extent d ∝ ε^(1/9), and d < d_plane.",
        scenes='wrinkle_eps_sweep',
        observable='d_mid',
        fit='power_law',
        paper_value=0.1111111111111111,
        tolerance=0.03,
        tolerance_why='an exponent read off a log–log plot over one decade',
        needs=_W,
        companions=('d_avg',),
    ),
    Claim(
        id='wrinkle_xstar_convergence',
        source='Fig. 4',
        statement=('|x*(ε) − x*_TFT| ∝ ε^(1/3) (x* on the midline; x*_TFT the end of the TFT taut zone), '
                   'with x*(ε) < x*_plane.'),
        scenes='wrinkle_eps_sweep',
        observable='x_star_mid',
        fit='power_law',
        paper_value=0.3333333333333333,
        tolerance=0.05,
        tolerance_why='an exponent read off the inset of Fig. 4',
        needs=('wrinkled', 'tension_field'),
        reference='tension_field',
        combine='abs_difference',
    ),
    Claim(
        id='wrinkle_energy_gain_finite',
        source='Fig. 5A',
        statement=('U_plane − U(ε) → U_plane − U_TFT > 0 as ε → 0: the gain at the smallest ε over the TFT '
                   "gain, each on its solve's own mesh."),
        scenes='wrinkle_eps_sweep',
        observable='energy_gain',
        fit='value',
        paper_value=1.0,
        tolerance=0.1,
        tolerance_why='the gain at the smallest ε within 10 % of the TFT gain',
        needs=('wrinkled', 'tension_field'),
        point='smallest',
        reference='tension_field',
        combine='ratio',
    ),
    Claim(
        id='wrinkle_subdominant_energy',
        source='Fig. 5B; §III',
        statement='U(ε) − U_TFT ∝ ε^(1/3) (heuristic: 13/36).',
        scenes='wrinkle_eps_sweep',
        observable='U',
        fit='power_law',
        paper_value=0.3333333333333333,
        tolerance=0.05,
        tolerance_why='an exponent read off Fig. 5B; 13/36 − 1/3 = 0.028 lies inside',
        needs=('wrinkled', 'tension_field'),
        reference='tension_field',
        combine='difference',
    ),
    Claim(
        id='wrinkle_confinement_convergence',
        source='Fig. 6C',
        statement=("|Φ²(0; ε) − Φ²_TFT(0)| ∝ ε^(1/2) (Φ²(0; ε) from ζ by Eq. 9; Φ²_TFT(0) the solver's "
                   'measured confinement).'),
        scenes='wrinkle_eps_sweep',
        observable='phi2_center',
        fit='power_law',
        paper_value=0.5,
        tolerance=0.1,
        tolerance_why='an exponent read off the inset of Fig. 6C',
        needs=('wrinkled', 'tension_field'),
        reference='tension_field',
        combine='abs_difference',
    ),
    Claim(
        id='wrinkle_contraction_convergence',
        source='Fig. 6B; Eq. 12',
        statement=('Δ̃(x; ε) → Δ̃_TFT(x) as ε → 0: max_x |Δ̃(x; ε) − Δ̃_TFT(x)| ∝ ε^β with β > 0 (paper: ≈ '
                   '1/2).'),
        scenes='wrinkle_eps_sweep',
        observable='delta',
        fit='power_law',
        paper_value=0.5,
        tolerance=0.25,
        tolerance_why='convergence means a positive exponent; the paper suggests ≈ 1/2',
        needs=('wrinkled', 'tension_field'),
        reference='tension_field',
        combine='profile_deviation',
    ),
    Claim(
        id='wrinkle_stress_to_tft',
        source='Eq. 8',
        statement=('σ_ij(ε) → σ_ij^TFT as ε → 0: max_x |σ_yy(x, 0; ε) − σ_yy^TFT(x, 0)|/T ∝ ε^β with β > 0 '
                   '(Eq. 8).'),
        scenes='wrinkle_eps_sweep',
        observable='sigma_yy_mid',
        fit='power_law',
        paper_value=0.25,
        tolerance=0.2,
        tolerance_why='convergence means a positive exponent β (Eq. 8)',
        needs=('wrinkled', 'tension_field'),
        reference='tension_field',
        combine='profile_deviation',
    ),
    Claim(
        id='wrinkle_amplitude_ratio_eps_independent',
        source='Fig. 7C',
        statement='A/λ at the centre does not depend on ε.',
        scenes='wrinkle_eps_sweep',
        observable='amplitude_ratio',
        fit='spread',
        paper_value=0.0,
        tolerance=0.1,
        tolerance_why="'not affected' read as within 10 % over the sweep",
        needs=_W,
    ),
    Claim(
        id='wrinkle_amplitude_ratio_vs_tft',
        source='Eq. 13; Fig. 7D',
        statement='(A/λ)/Φ_TFT(0) is constant in T̃ (the paper observes ∝ T̃^0.06).',
        scenes='wrinkle_T_sweep',
        observable='amplitude_ratio',
        fit='power_law',
        paper_value=0.0,
        tolerance=0.1,
        tolerance_why="constant ⇔ exponent 0; the paper's 0.06 lies inside",
        needs=('wrinkled', 'tension_field'),
        reference='tension_field',
        reference_observable='phi_center',
        combine='ratio',
    ),
    Claim(
        id='wrinkle_half_width',
        source='Fig. 7B; §V.A',
        statement='Wrinkles are confined to the central half of the width.',
        scenes='wrinkle_eps_sweep',
        observable='wrinkle_half_width_fraction',
        fit='value',
        paper_value=0.5,
        tolerance=0.1,
        tolerance_why=('the transverse extent of |ζ| > 10 % of its maximum, as a fraction of W, at the '
                       'smallest ε'),
        needs=_W,
        point='smallest',
    ),
    Claim(
        id='wrinkle_whole_length',
        source='§I; Fig. 9',
        statement=('Wrinkles fill the sheet between the taut zones, unlike the localized buckling mode.'),
        scenes='wrinkle_eps_sweep',
        observable='wrinkle_length_fraction',
        fit='greater',
        paper_value=0.8,
        tolerance=0.0,
        tolerance_why='≥ 80 % of the length between the taut zones wrinkled',
        needs=_W,
    ),
    Claim(
        id='wrinkle_wavelength_eps',
        source='Fig. 8A',
        statement='λ ∝ ε^(1/4).',
        scenes='wrinkle_eps_sweep',
        observable='wrinkle_wavelength',
        fit='power_law',
        paper_value=0.25,
        tolerance=0.03,
        tolerance_why="the paper reports 'excellent agreement' with 1/4",
        needs=_W,
    ),
    Claim(
        id='wrinkle_wavelength_tension_independent',
        source='Fig. 8B',
        statement='λ ε^(−1/4) does not depend on T̃.',
        scenes='wrinkle_T_sweep',
        observable='wrinkle_wavelength',
        fit='spread',
        paper_value=0.0,
        tolerance=0.1,
        tolerance_why="'nearly constant' read as within 10 %",
        needs=_W,
    ),
    Claim(
        id='wrinkle_residual_stress_bending',
        source='Eq. 15',
        statement='The residual compression scales as σ_res ∝ −B/λ².',
        scenes='wrinkle_eps_sweep',
        observable='residual_stress_times_lambda2_over_B',
        fit='spread',
        paper_value=0.0,
        tolerance=0.2,
        tolerance_why='a scaling relation: σ_res λ²/B constant within 20 %',
        needs=_W,
    ),
    # ---- Cerda–Mahadevan model and the paper's open questions --------------------------------------------
    Claim(
        id='cm_wavelength_length',
        source='Eq. 1a, 17–19; §V.C',
        statement='λ/W ∝ ε^(1/4) L̃^(1/2) (CM; scenario A) versus L̃^(1/4) (scenario B).',
        scenes='wrinkle_L_sweep',
        observable='wrinkle_wavelength',
        fit='power_law',
        paper_value=0.5,
        tolerance=0.1,
        tolerance_why="CM's exponent 1/2; an exponent near 1/4 supports scenario B instead",
        needs=_W,
    ),
    Claim(
        id='cm_amplitude',
        source='Eq. 1b; §V.A',
        statement="CM's amplitude A ∝ √(ν T̃) λ: A/λ ∝ T̃^(1/2).",
        scenes='wrinkle_T_sweep',
        observable='amplitude_ratio',
        fit='power_law',
        paper_value=0.5,
        tolerance=0.05,
        tolerance_why="CM's exponent; the paper predicts A/λ ∝ Φ_TFT(0) instead",
        needs=_W,
    ),
    Claim(
        id='cm_inextensibility',
        source='Eq. 12; §II.C',
        statement=("CM's transverse inextensibility Φ² = Δ̃ (no transverse strain), against the paper's Φ² "
                   '= Δ̃ − ν T̃: (Δ̃ − Φ²)/(ν T̃) is 0 for CM and 1 for the paper.'),
        scenes='tft',
        observable='strain_gap_over_nuT',
        fit='value',
        paper_value=0.0,
        tolerance=0.1,
        tolerance_why="CM's value 0; a value near 1 refutes CM in favour of the paper's Eq. 11",
        needs=_TFT,
        refuted=('(Δ̃ − Φ²)/(νT̃) ≈ 1, not 0: the TFT sheet keeps its Poisson strain −νT̃ and wrinkles '
                 "waste only the excess contraction — CM's inextensibility is refuted, the paper's Eq. 11 "
                 'confirmed'),
        refuted_by=('fem', 'dmesh'),
    ),
)


def validate(claims: tuple[Claim, ...]) -> None:
    """Unique ids (no solver name inside), known scene sets, observables, fits, states; ≥ 3 sweep
    points for fitted claims on every tier."""
    seen: set[str] = set()
    for c in claims:
        where = f"claim {c.id!r}"
        if c.id in seen:
            raise ValueError(f"{where}: duplicate id")
        seen.add(c.id)
        if any(s in c.id for s in SOLVER_NAMES):
            raise ValueError(f"{where}: an id must not contain a solver's name (pytest -k matches substrings)")
        if c.scenes not in SCENE_SETS:
            raise ValueError(f"{where}: unknown scene set {c.scenes!r}")
        if c.reference and c.reference not in STATES:
            raise ValueError(f"{where}: reference must be a state {STATES}, got {c.reference!r}")
        if c.reference and c.reference not in c.needs:
            raise ValueError(f"{where}: its reference state {c.reference!r} must be among its needs")
        if c.fit not in FITS:
            raise ValueError(f"{where}: fit must be one of {FITS}, got {c.fit!r}")
        if c.combine not in COMBINES or bool(c.combine) != bool(c.reference):
            raise ValueError(f"{where}: combine {c.combine!r} needs a reference state and vice versa")
        if c.point not in POINTS:
            raise ValueError(f"{where}: point must be one of {POINTS}, got {c.point!r}")
        params = SCENE_SETS[c.scenes].base.__dataclass_fields__
        names = (c.x, *c.companions, *c.observables, c.reference_observable)
        if c.combine == "profile_deviation":
            if c.observable not in PROFILES:
                raise ValueError(f"{where}: profile_deviation needs a stored profile {sorted(PROFILES)}")
        else:
            names = (c.observable, *names)
        for name in names:
            if name and name not in OBSERVABLES and name not in params:
                raise ValueError(f"{where}: unknown observable {name!r} (register it in repro.observables.registry)")
        if c.fit == "mesh_variation" and not c.observables:
            raise ValueError(f"{where}: mesh_variation needs observables")
        if c.fit != "mesh_variation" and not c.observable:
            raise ValueError(f"{where}: needs an observable")
        if not set(c.needs) <= set(STATES) or SCENE_SETS[c.scenes].state not in c.needs:
            raise ValueError(f"{where}: needs {c.needs} must be states and include its scenes' state")
        for tier in TIERS:
            n = len(scenes_of(c, tier))
            if c.fit in ("power_law", "spread") and n < 3:
                raise ValueError(f"{where}: a {c.fit} fit needs ≥ 3 sweep points, the {tier} scene set has {n}")
            if c.fit in ("value", "mesh_variation") and n != 1:
                raise ValueError(f"{where}: a {c.fit} claim needs a single scene, the {tier} set has {n}")
        if not (c.tolerance >= 0 and c.tolerance_why and c.source and c.statement):
            raise ValueError(f"{where}: tolerance ≥ 0 with a justification, source and statement are required")
        if bool(c.refuted) != bool(c.refuted_by) or not set(c.refuted_by) <= set(c.solvers):
            raise ValueError(f"{where}: a refutation needs both the finding and the solvers it holds for")
        if not set(c.solvers) <= set(SOLVER_NAMES):
            raise ValueError(f"{where}: unknown solver in {c.solvers}")


def scenes_of(c: Claim, tier: str = "ci") -> tuple:
    """The scenes of a claim's sweep on ``tier`` (restricted to ``subset`` and ``point``)."""
    ss = SCENE_SETS[c.scenes]
    scenes = ss.scenes(tier)
    if c.subset:
        lo, hi = c.subset
        scenes = tuple(s for s in scenes if lo <= getattr(s, ss.parameter) <= hi)
    if c.point and scenes:
        pick = min if c.point == "smallest" else max
        scenes = (pick(scenes, key=lambda s: getattr(s, ss.parameter)),)
    return scenes


def by_id(claim_id: str) -> Claim:
    for c in CLAIMS:
        if c.id == claim_id:
            return c
    raise KeyError(f"no claim {claim_id!r}; see `python -m repro list`")


validate(CLAIMS)
