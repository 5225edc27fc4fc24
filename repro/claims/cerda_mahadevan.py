"""Claims: The Cerda–Mahadevan model and the paper's open questions."""

from __future__ import annotations

from repro.claims.record import Claim, _W, _TFT

CLAIMS: tuple[Claim, ...] = (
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
