"""Claims: Part I baselines: the planar state."""

from __future__ import annotations

from repro.claims.record import Claim

CLAIMS: tuple[Claim, ...] = (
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
)
