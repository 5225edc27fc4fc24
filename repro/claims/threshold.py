"""Claims: Part I baselines: the buckling threshold."""

from __future__ import annotations

from repro.claims.record import Claim

CLAIMS: tuple[Claim, ...] = (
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
)
