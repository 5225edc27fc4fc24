"""A fake solver with an analytic planar field, for testing the harness without real solves."""

from __future__ import annotations

import os
import time

import numpy as np

from solvers.api import NotSupported, Solution, SolveMeta


class FakeSolver:
    """σ_yy(s, y) = T·(a·e^{−s} − b·e^{−s/2})·… with a known sign change; u_y = −νT y.

    ``fail_T`` makes scenes with that T raise; ``unconverged_T`` returns converged=False;
    ``delay`` sleeps per solve; ``marker_dir`` gets one file per finished solve.
    """

    name = "fem"
    states = ("planar",)
    small_strain = True
    ladder_shift: dict[str, int] = {}
    unavailable = ""

    def __init__(self, fail_T=None, unconverged_T=None, delay=0.0, marker_dir=None):
        self.fail_T, self.unconverged_T = fail_T, unconverged_T
        self.delay, self.marker_dir = delay, marker_dir
        self.calls = 0

    def solve(self, scene, resolution):
        if scene.state not in self.states:
            raise NotSupported(scene.state)
        self.calls += 1
        if self.delay:
            time.sleep(self.delay)
        if self.fail_T is not None and scene.T == self.fail_T:
            raise np.linalg.LinAlgError("Singular matrix (fake)")
        T, nu, L = scene.T, scene.nu, scene.L
        h = resolution.h(L)

        def stress(x, y):
            s = L / 2 - np.abs(np.asarray(x, float))
            syy = T * (0.2 * np.exp(-4 * s) - 0.3 * np.exp(-3 * s) * (s > 0) * 0
                       + 0.05 * (np.exp(-2 * s) - 2 * np.exp(-1.5 * s) * (1 + h**2)))
            return np.vstack([np.full_like(s, T), syy, np.zeros_like(s)])

        def disp(x, y):
            x, y = np.asarray(x, float), np.asarray(y, float)
            return np.vstack([T * x, -nu * T * y, np.zeros_like(x)])

        meta = SolveMeta("fake", converged=scene.T != self.unconverged_T, iterations=1, residual=0.0,
                         n_dofs=10, wall_time=0.001, message="fake")
        if self.marker_dir:
            marker = f"{scene.key()}-{resolution.key()}-{time.time_ns()}"
            open(os.path.join(self.marker_dir, marker), "w").close()
        return Solution(scene, resolution, meta, sample_stress=stress, sample_displacement=disp,
                        energy=-0.5 * T**2 * L, realized_tension=T)
