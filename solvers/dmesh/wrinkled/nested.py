r"""Nested iteration on a ladder sized from the expected wavelength (:mod:`.ladder`, issue 19).

Coarse → fine: the coarsest level (≥ ``rows_start`` rows per expected period) starts from the sine seed
with the expected wavenumber (``"sine<k>"``, :mod:`.starts`) unless ``scene.start`` asks for another start;
every finer level starts from the previous level's minima of each parity, interpolated
(:func:`solvers.dmesh.wrinkled.driver._prolong`); the finest level is meant to be a polish.  If the
coarsest level's measured wavelength leaves it with fewer than ``0.8 rows_start`` rows, the ladder is
re-planned once with that wavelength (and re-seeded with its wavenumber).

The Solution is the finest level's; ``meta.extra["levels"]`` records, per level, its mesh (n_x, n_y,
triangles, h_across), the rows per period expected and measured (λ of the lowest branch / h_across), the
Newton steps and numeric factorizations per parity, the wall time and whether it was certified.
"""

from __future__ import annotations

import dataclasses
import time
from typing import Any

import numpy as np

from solvers.api import Resolution, Scene, Solution
from solvers.dmesh.wrinkled import driver as _driver
from solvers.dmesh.wrinkled.ladder import (ROWS_START, LadderLevel, expected_wavelength, lambda_ladder,
                                           level_mesh, rows_per_period, seed_wavenumber)

__all__ = ["solve_nested", "level_record"]


def level_record(sol: Solution, level: LadderLevel, start: str) -> dict[str, Any]:
    """What one level did: mesh, rows per period (expected and measured), steps and factorizations."""
    best = min(sol.branches, key=lambda b: b.energy) if sol.branches else None
    lam = float(best.wavelength) if best is not None else float("nan")
    pp = sol.meta.extra.get("per_parity", [])
    return {
        "nx": level.nx, "ny": level.ny, "n_triangles": int(sol.meta.extra.get("n_triangles_mesh", 0)),
        "h_across": float(sol.h_across), "rows_expected": float(level.rows_expected), "wavelength": lam,
        "rows": rows_per_period(lam, sol.h_across) if np.isfinite(lam) else float("nan"),
        "n_wrinkles": int(best.n_wrinkles) if best is not None else 0,
        "steps": [int(p["iterations"]) for p in pp], "n_factor": [int(p.get("n_factor", 0)) for p in pp],
        "parities": [tuple(p["parity"]) for p in pp], "wall": float(sol.meta.wall_time),
        "certified": bool(sol.certificate is not None and sol.certificate.certified), "start": start,
        "dofs_solved": int(sol.meta.extra.get("n_dofs_solved", 0)),
    }


def solve_nested(scene: Scene, resolution: Resolution, *, mesh: tuple[np.ndarray, np.ndarray] | None = None,
                 rows_start: float = ROWS_START, aspect: float = 1.0, max_ratio: float = 2.5,
                 parities: tuple[tuple[int, int], ...] = ((1, 1), (1, -1)), rtol: float = 1e-9,
                 nc_rtol: float = 1e-7, max_iter: int = 400, time_limit: float = 1200.0,
                 minimizer: dict[str, Any] | None = None, replan: bool = True) -> Solution:
    """The wrinkled state by nested iteration on :func:`.ladder.lambda_ladder` (see the module docstring).

    ``mesh`` is the finest quarter mesh (default: the planar solver's for ``resolution``); ``time_limit``
    bounds each level; ``minimizer`` holds extra options of the Newton minimizer for every level.
    """
    t0 = time.perf_counter()
    if mesh is None:
        from solvers.dmesh.planar import planar_mesh

        mesh = planar_mesh(scene.L, resolution.n_triangles(scene.L), symmetric=True)
    n_fine = 4 * int(mesh[1].shape[0])
    levels = lambda_ladder(scene.eps, scene.L, n_fine, rows_start=rows_start, aspect=aspect,
                           max_ratio=max_ratio)
    lam_exp = expected_wavelength(scene.eps, scene.L)
    records: list[dict[str, Any]] = []
    given = None
    i = 0
    replanned = False
    sol = None
    while i < len(levels):
        lev = levels[i]
        fine = i == len(levels) - 1
        lmesh = mesh if fine else level_mesh(lev, scene.L)
        res = resolution if fine else Resolution.budget(lev.n_triangles, resolution.tier)
        start = scene.start
        if given is None and scene.start == "default":
            start = f"sine{seed_wavenumber(lam_exp)}"
        sc = scene.replace(start=start) if given is None else scene
        sol, states = _driver._solve_wrinkled(
            sc, res, parities=parities, rtol=rtol, nc_rtol=nc_rtol, max_iter=max_iter, time_limit=time_limit,
            hessian="exact", mesh=lmesh, continuation=False, given_coarse=given, minimizer=minimizer)
        records.append(level_record(sol, lev, start if given is None else f"continued from level {i - 1}"))
        rows = records[-1]["rows"]
        if (replan and not replanned and given is None and not fine and np.isfinite(rows)
                and rows < 0.8 * rows_start):
            # the coarsest level resolved its own λ with too few rows: re-plan with the measured λ
            replanned = True
            lam_exp = records[-1]["wavelength"]
            levels = lambda_ladder(scene.eps, scene.L, n_fine, rows_start=rows_start, aspect=aspect,
                                   max_ratio=max_ratio, wavelength=lam_exp)
            records[-1]["replanned"] = True
            i = 0
            continue
        given = (f"n{lev.n_triangles}", states)
        i += 1
    assert sol is not None
    sol.meta.extra["levels"] = records
    sol.meta.extra["ladder"] = {"kind": "lambda", "rows_start": rows_start, "aspect": aspect,
                                "max_ratio": max_ratio, "expected_wavelength": expected_wavelength(scene.eps,
                                                                                                  scene.L),
                                "wall": time.perf_counter() - t0}
    return dataclasses.replace(sol, meta=dataclasses.replace(sol.meta, wall_time=time.perf_counter() - t0))
