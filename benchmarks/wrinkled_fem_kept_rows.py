"""Rows per wrinkle period along fem's kept ε chains (``results/<tier>/keep/fem-<solver version>/``).

Each kept chain point (``solvers.fem.wrinkled.eps_chain._keep``) holds the class minimum's raw fields on
its (companion) mesh.  ζ's node values across the width, on the x line of the largest deflection, give
the dominant transverse period in y lines (zero-padded FFT): the 2λ/h of the ``rows_per_wavelength``
observable (repro/observables/wrinkled.py), read before the level's own polish.  So a chain run ahead of
the archive says whether a level will resolve λ (2λ/h ≥ ``rows_needed``, 10.8 for fem) at each ε before
its row exists.  No solve; reads files only.

    python benchmarks/wrinkled_fem_kept_rows.py results/standard/keep/fem-8015123e27
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

PAD = 16  # zero padding of the FFT: the period to 1/16 of a grid step


def period_rows(zeta_nodes: np.ndarray) -> tuple[int, float]:
    """(x line of the largest |ζ|, ζ's dominant period across the width in y lines there)."""
    i = int(np.argmax(np.abs(zeta_nodes).max(axis=1)))
    row = zeta_nodes[i] - zeta_nodes[i].mean()
    spectrum = np.abs(np.fft.rfft(row, n=PAD * row.size))
    k = int(np.argmax(spectrum[1:])) + 1
    return i, PAD * row.size / k


def main(folder: Path) -> None:
    rows = []
    for f in folder.glob("*.npz"):
        with np.load(f, allow_pickle=False) as z:
            d = json.loads(str(z["description"]))  # [..., parity, ε, scaling, x bytes, y bytes]
            zeta = z["raw_zeta"][::2, ::2]  # Hermite fields: node values at even indices
        parity, eps, nx, ny = int(d[-5].strip("'")), float(d[-4]), int(d[-2]) // 8, int(d[-1]) // 8
        i, p = period_rows(zeta)
        rows.append((ny, nx, parity, eps, i, p))
    print(f"{'y lines':>7} {'x lines':>7} {'class':>7} {'ε':>10} {'x line':>6} {'2λ/h':>6}")
    for ny, nx, parity, eps, i, p in sorted(rows, key=lambda r: (r[0], r[1], -r[2], -r[3])):
        print(f"{ny:7d} {nx:7d} {'y-even' if parity == 1 else 'y-odd':>7} {eps:10.4g} {i:6d} {p:6.2f}")


if __name__ == "__main__":
    main(Path(sys.argv[1]))
