"""Convergence study behind ``solvers.fem.wrinkled.ROWS_NEEDED``: one branch followed across meshes.

The y-even class of the t/W = 4e-5 scene (T̃ = 0.01, L̃ = 8, ν = 0.4) is solved from ``start`` on the
first level given and prolonged level by level (mesh sequencing, ``solve_class(..., trace=...)``), so
every level holds the same branch.  Printed per level: λ (zero crossings of ζ(0, y) nearest y = 0), the
half-wave count, A = max |ζ(0, y)|, U, U_plane − U and rows per λ; then the relative change to the
finest level.

    python benchmarks/bench_wrinkled_fem_convergence.py sine8 -1 0 1
"""

from __future__ import annotations

import sys
import time

import numpy as np

from solvers.api import Resolution, Scene
from solvers.fem import wrinkled as w
from solvers.fem.wrinkled import field as wf


def main() -> None:
    start, levels = sys.argv[1], [int(a) for a in sys.argv[2:]]
    scene = Scene.from_thickness(4e-5, state="wrinkled", start=start)
    meshes = [w.wrinkle_nodes(scene.L, Resolution("ci", lev)) for lev in levels]
    trace: list[dict] = []
    t0 = time.perf_counter()
    cs = w.solve_class(scene, meshes, 1, trace=trace)
    print("total", f"{time.perf_counter() - t0:.1f}s", cs.info)
    rows = []
    for lev, r in zip(levels, trace):
        field = wf.WrinkledField(r["x"], r["y"], r["raw"], scene.nu)
        y = np.linspace(-0.5, 0.5, 20001)
        z = field.derivative("zeta", 0 * y, y)
        lam, n_half = wf.wrinkle_count(y, z)
        A = float(np.abs(z).max())
        h = float(np.diff(r["y"])[len(r["y"]) // 2])
        gain = r["planar_energy"] - r["energy"]
        rows.append((lev, lam, A, r["energy"], gain, lam / h))
        print(f"ci{lev:+d}: ny={len(r['y']) - 1} nx={len(r['x']) - 1} its={r['result'].iterations} "
              f"conv={r['result'].converged} lambda={lam:.6f} half-waves={n_half} A={A:.6e} "
              f"U={r['energy']:.13e} gain={gain:.6e} rows/lambda={lam / h:.2f}")
    fine = rows[-1]
    for r in rows[:-1]:
        print(f"ci{r[0]:+d} vs finest: lambda {abs(r[1] / fine[1] - 1):.2e} A {abs(r[2] / fine[2] - 1):.2e} "
              f"U {abs(r[3] / fine[3] - 1):.2e} gain {abs(r[4] / fine[4] - 1):.2e} (rows/lambda {r[5]:.2f})")


if __name__ == "__main__":
    main()
