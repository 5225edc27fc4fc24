r"""Wrinkled state (0 < ε ≪ ε_c) of the stretched ribbon through Surface Evolver, the paper's own model.

Model (Xin & Davidovitch, Part II, Sec. II Eqs. 1–3, Sec. V; the paper's SE model): the enthalpy

    U = E_s + E_b − 2TW·grip,   E_b = (B/2)∫[(tr b)² − 2(1−ν) det b] dA,   B = ε T̃ W² (Y W², W = 1),

E_s SE's ``linear_elastic`` (Eq. S1 of :mod:`solvers.evolver.kinematics`), E_b SE's
``star_perp_sq_mean_curvature`` (modulus 2B) + ``star_gauss_curvature`` on interior vertices (modulus
−(1−ν)B): Eq. D2 of :mod:`solvers.evolver.datafile`, whose docstring gives the normalization and its source
(SE manual); tests/solvers/evolver/test_bending.py checks it on a cylinder and a sphere cap.
NOTE (SE 2.70, measured): a vertex on a constraint is treated by the curvature methods as lying on a
mirror plane (F, N projected on it); with the z = 0 clamp constraints that projection is 0/0 at the
clamp-row corners (a ci −2 sheet with a 1e-2 sine seed read E_b = 0.0227, not 1.9e-9, at B = 2e-9),
so every constraint is declared ``nonwall``.  NOTE: the manual lists no Hessian for
star_gauss_curvature, but SE 2.70 forms one: on a deformed free sheet its inertia at 6 shifts equals that
of a central-difference Hessian of the angle-deficit energy (tests/solvers/evolver/test_bending.py).

Clamps x = ±L̃/2: rigid grips, u_y = 0, ζ = 0, and ∂ₓζ = 0 by ζ = 0 also on the vertices next to each clamp
(``slope_clamp``, :mod:`solvers.evolver.datafile`): SE's curvature methods have no ghost vertices, so the
mirror-ghost route of dmesh is not available.  The **full sheet** is solved (no symmetry imposed): simpler,
and the interior-vertex Gaussian term needs the full mesh's boundary.

Start: the planar state (:mod:`solvers.evolver.planar`, quarter, sampled onto the full mesh) plus
ζ₀ = a₀ b(x) cos(2πk y) + noise 10⁻³ a₀ ξ (ξ uniform in [−1, 1], seed ``scene.seed``), b(x) = cos²(πx/L̃)
(``scene.start = "random"``: the noise alone, amplitude a₀; "default" and "threshold" use the sine
seed); k from ``scene.start = "sine<k>"``, else k = round(1/λ_e), λ_e = 0.83 (16π²ε)^{1/4} L̃^{1/2} (the
Cerda–Mahadevan estimate times the λ/λ_CM measured by dmesh, solvers/dmesh/wrinkled/ladder.py).

SE run (``hessian_normal off``, double build as the tension field): repeat ``eigenprobe −κ``; if
eigenneg > 0 ``saddle`` then ``hessian_seek``, else a plain Newton step ``hessian``; until U changes by
≤ 1e-13|U| in 3 successive rounds with no
eigenvalue below −κ; then ``eigenprobe −κ`` and ``eigenprobe 0`` at the final state (κ = nc_rtol T̃/h² in
the lumped-area metric, converted to SE's Euclidean metric as in :mod:`solvers.evolver.tension_field`).
``converged`` = energy still AND no eigenvalue below −κ; otherwise the message names the criterion that
failed.  NOTE (measured, ci 0 continued from the ci −1 minimum): ``hessian_seek`` also where the Hessian is
positive definite stopped at 200 rounds with U still falling; the plain Newton step converged and was
certified in 48 rounds (ci −1: 14 vs 15 rounds, the same U to 15 digits).  NOTE: the gradient is not
recomputed independently (the bending gradient is SE's alone); the
certificate's ``gradient_norm`` is SE's largest projected vertex force (computed at the start of the
last step: it lags one step) over 2T̃W.  ``realized_tension`` is the clamp reaction of the stretching
energy alone (Eq. R1 of :mod:`solvers.evolver.fields`; the bending forces on the clamp rows, O(B), are
left out).
"""

from __future__ import annotations

import math
import re
import time

import numpy as np

from solvers.api import Branch, MinimumCertificate, Resolution, Scene, Solution, SolveMeta
from solvers.evolver.datafile import SheetModel, write_datafile
from solvers.evolver.fields import fields, residual
from solvers.evolver.mesh import Locator, TOL, mirror_quarter, quarter_mesh
from solvers.evolver.planar import solve_planar
from solvers.evolver.runner import grip_pdelta, require_evolver, run_evolver
from solvers.evolver.scripts import PRELUDE, dump_vertices

__all__ = ["ROWS_NEEDED", "CONTINUATION_BASE", "centre_pattern", "seed_k", "solve", "solve_wrinkled"]

PRECISION = "double"
#: Rows per wavelength for 1 % on λ, A and U: dmesh's measurement (solvers/dmesh/wrinkled/driver.py) on the
#: same mesh; NOT measured for SE's discrete bending energy.
ROWS_NEEDED = 20.0
#: λ/λ_CM measured by dmesh on the default scene (solvers/dmesh/wrinkled/ladder.py, LAMBDA_OVER_CM).
LAMBDA_OVER_CM = 0.83
#: ``solve`` solves this level from the seed and every level above from the one below (mesh continuation).
#: NOTE: measured (package docstring): ci 0 from the seed ran out of 420 s after 181 rounds; from the
#: ci −1 minimum it converged and was certified in 48.
CONTINUATION_BASE = -1


def seed_k(scene: Scene) -> int:
    """k of the start ζ₀ ∝ cos(2πk y): from ``scene.start = "sine<k>"``, else round(1/λ_e) with
    λ_e = 0.83 (16π²ε)^{1/4} √L̃ (Cerda–Mahadevan, PRL 90, 074302; Part II Eq. 1a)."""
    mt = re.fullmatch(r"sine(\d+)", scene.start)
    if mt:
        return int(mt.group(1))
    lam = LAMBDA_OVER_CM * (16.0 * math.pi**2 * scene.eps) ** 0.25 * math.sqrt(scene.L)
    return max(1, int(round(1.0 / lam)))


def centre_pattern(X: np.ndarray, tri: np.ndarray, zeta: np.ndarray, n: int = 4001) -> tuple[float, int]:
    """(period, half-waves) of ζ(0, y): period = 2 × the mean spacing of consecutive zero crossings within
    |y| ≤ ¼ (NaN if < 2), half-waves = sign changes + 1 over the width, lobes above 1 % of max|ζ| only."""
    ys = np.linspace(-0.5, 0.5, n)
    z = Locator.build(X, tri).interpolate(zeta, np.zeros_like(ys), ys)[0]
    zmax = float(np.nanmax(np.abs(z)))
    if not zmax > 0.0:
        return float("nan"), 0
    s = np.where(np.abs(z) > 1e-2 * zmax, np.sign(z), 0.0)
    nz = np.flatnonzero(s != 0)
    changes = np.flatnonzero(np.diff(s[nz]) != 0)
    cross = []
    for c in changes:
        i, j = nz[c], nz[c + 1]
        k = i + int(np.flatnonzero(np.sign(z[i:j + 1]) != np.sign(z[i]))[0]) - 1
        cross.append(ys[k] + (ys[k + 1] - ys[k]) * z[k] / (z[k] - z[k + 1]))
    inner = np.array([c for c in cross if abs(c) <= 0.25])
    period = float(2.0 * np.mean(np.diff(inner))) if inner.size >= 2 else float("nan")
    return period, int(changes.size + 1)


def _script(max_iter: int, kappa: float, rel_tol: float, n_still: int) -> str:
    return (
        PRELUDE + "nstill := 0\n"
        f"for ( itn := 1 ; itn <= {max_iter} ; itn++ ) {{ e0 := total_energy; eigenprobe {-kappa!r}; "
        "nneg := eigenneg; if nneg > 0 then { saddle; hessian_seek } else hessian; de := e0 - total_energy; "
        f'printf "ITER %d %.17g %.17g %d\\n", itn, total_energy, de, nneg; '
        f"if nneg == 0 and abs(de) <= {rel_tol!r}*abs(total_energy) then nstill := nstill + 1 "
        "else nstill := 0; "
        f"if nstill >= {n_still} then break; }};\n"
        f"eigenprobe {-kappa!r}\nnk := eigenneg\neigenprobe 0\n"
        'printf "EIG %d %d %d %d\\n", nk, eigenneg, eigenzero, eigenpos\n'
        "recalc\n"
        'printf "RESULT %.17g %.17g %.17g %.17g %.17g\\n", total_energy, grip, bend.value, gbend.value, '
        "max(vertex, sqrt(v_force[1]^2+v_force[2]^2+v_force[3]^2))\n"
        + dump_vertices() + "quit\n")


def solve_wrinkled(scene: Scene, resolution: Resolution, *, amplitude: float = 1e-3, nc_rtol: float = 1e-7,
                   rel_tol: float = 1e-13, max_iter: int = 200, time_limit: float = 900.0,
                   start_from: Solution | None = None) -> Solution:
    """Wrinkled state on the full sheet through SE (module docstring).

    Parameters
    ----------
    amplitude : a₀ of the sine seed (units of W).  NOTE: 1e-3 (default) reaches the ci −1 minimum in 14
        rounds, 1e-2 (stretching far above the wrinkles' own) in 51 rounds, to the same U (15 digits).
    nc_rtol : κ = nc_rtol · T̃/h² (per unit area); Euclidean eigenvalues above −κ m̄ count as stable.
    rel_tol : U still to rel_tol·|U| for 3 rounds.  max_iter, time_limit : rounds and wall seconds of SE.
    start_from : a coarser solve of the same scene: its displacement, interpolated linearly, replaces the
        planar state + sine seed (mesh continuation; the seeded noise is kept).
    """
    require_evolver(PRECISION)
    t0 = time.perf_counter()
    if scene.state != "wrinkled":
        raise ValueError(f"solvers.evolver.wrinkled solves state 'wrinkled', got {scene.state!r}")
    if not scene.eps > 0.0:
        raise ValueError(f"the wrinkled state needs eps > 0, got {scene.eps!r}")
    n_budget = resolution.n_triangles(scene.L)
    h = resolution.h(scene.L)
    Xq, tq = quarter_mesh(scene.L, n_budget)
    Xf, tf = mirror_quarter(Xq, tq)
    kappa = nc_rtol * scene.T / h**2 * (scene.L / Xf.shape[0])
    planar = solve_planar(scene.replace(state="planar", eps=0.0), resolution, mesh=(Xq, tq))
    U_plane = float(planar.energy)
    u0 = planar.sample_displacement(Xf[:, 0], Xf[:, 1]).T.copy()
    k = seed_k(scene)
    rng = np.random.default_rng(scene.seed)
    b = np.cos(np.pi * Xf[:, 0] / scene.L) ** 2
    shape = 0.0 if scene.start == "random" else b * np.cos(2.0 * np.pi * k * Xf[:, 1])
    noise = (1.0 if scene.start == "random" else 1e-3) * rng.uniform(-1.0, 1.0, Xf.shape[0])
    u0[:, 2] = amplitude * (shape + noise)
    if start_from is not None:
        uc = start_from.sample_displacement(Xf[:, 0], Xf[:, 1]).T
        if not np.all(np.isfinite(uc)):
            raise ValueError("start_from could not be sampled at every vertex")
        u0 = uc.copy()
        u0[:, 2] += amplitude * noise
    u0[np.abs(np.abs(Xf[:, 0]) - 0.5 * scene.L) <= 1.01 * _dx(Xf) + TOL, 2] = 0.0  # clamp + slope rows
    m = SheetModel(Xf, tf, u0, scene.L, scene.nu, scene.T, scene.loading, scene.clamp, quarter=False,
                   planar=False, pdelta=grip_pdelta(PRECISION), bending=scene.bending_modulus)
    run = run_evolver(write_datafile(m), _script(max_iter, kappa, rel_tol, 3), Xf.shape[0],
                      max(time_limit - (time.perf_counter() - t0), 5.0), precision=PRECISION)
    iters = run.lines["ITER"]
    eig, res = run.last("EIG"), run.last("RESULT")
    if run.displacements is None or eig is None or res is None:
        why = "timed out" if run.timed_out else f"evolver exited {run.returncode} without a result"
        meta = SolveMeta("evolver", False, len(iters), math.nan, 0, time.perf_counter() - t0,
                         f"not converged: {why}", {"stdout_tail": run.stdout_tail[-1500:]})
        return Solution(scene=scene, resolution=resolution, meta=meta, reference_planar_energy=U_plane)
    u = run.displacements
    n_below, n_neg = int(eig[0]), int(eig[1])
    U, grip, e_bend, e_gauss, fmax = (float(v) for v in res[:5])
    force_scale = 2.0 * scene.T
    still = len(iters) >= 3 and all(int(r[3]) == 0 and abs(float(r[2])) <= rel_tol * abs(float(r[1]))
                                    for r in iters[-3:])
    converged = bool(still and n_below == 0)
    failed = [w for w, ok in ((f"energy not still (3 rounds |dU| <= {rel_tol:.0e}|U| with no eigenvalue "
                               f"< -kappa) after {len(iters)} rounds", still),
                              (f"{n_below} Hessian eigenvalues < -kappa = {-kappa:.2e} (a saddle)",
                               n_below == 0)) if not ok]
    msg = "converged and certified" if converged else "not converged: " + "; ".join(failed) + (
        ", timed out" if run.timed_out else "")
    f = fields(Xf, tf, u, scene.nu, quarter=False)
    _, realized = residual(m, u)
    # wrinkled: U below the planar U by more than 1e-10|U| (dmesh's ci −1 gain is 1.4e-6|U|); a flat
    # minimum has no pattern (its ζ is the seed's noise, relaxed)
    wrinkled = bool(U_plane - U > 1e-10 * abs(U_plane))
    period, n_half = centre_pattern(Xf, tf, u[:, 2]) if wrinkled else (float("nan"), 0)
    rows = np.unique(np.round(Xq[:, 1], 12))
    h_across = float(np.mean(np.diff(rows)))
    cert = MinimumCertificate(
        gradient_norm=fmax / force_scale, n_negative=n_below, symmetry="full",
        certified=converged,
        note=f"SE eigenprobe on the full sheet: {n_below} eigenvalues < -kappa = {-kappa:.3e}, {n_neg} < 0 "
             "(Euclidean metric, kappa_E = kappa * mean vertex area); gradient_norm = SE's max projected "
             "vertex force before the last step / (2T)")
    label = (f"continued from {start_from.resolution.key()}" if start_from is not None
             else f"{scene.start} start, sine k={k}, a0={amplitude:g}")
    branch = Branch(label=f"{label}; full sheet", energy=U, wavelength=period,
                    n_wrinkles=n_half, certified=converged, n_negative=n_below)
    meta = SolveMeta(
        solver="evolver", converged=converged, iterations=len(iters), residual=fmax / force_scale,
        n_dofs=int(3 * Xf.shape[0] + (scene.loading == "load")), wall_time=time.perf_counter() - t0,
        message=msg,
        extra={"domain": "full", "symmetry": "none", "n_triangles_mesh": int(tf.shape[0]),
               "n_triangles_budget": int(n_budget), "nc_tol_euclidean": kappa, "n_below_minus_kappa": n_below,
               "n_negative": n_neg, "seed_k": k, "seed_amplitude": amplitude,
               "start_from": start_from.resolution.key() if start_from is not None else None,
               "U_plane": U_plane,
               "planar_converged": bool(planar.meta.converged), "wrinkled": wrinkled,
               "energy_history": [float(r[1]) for r in iters], "se_binary": run.extra.get("binary"),
               "se_cpu": run.extra.get("cpu_time"), "E_bend": e_bend, "E_gauss": e_gauss,
               "stress_measure": "second Piola-Kirchhoff S = C:E (per flat facet)",
               "criterion": "U still to rel_tol|U| for 3 rounds with no eigenvalue < -kappa, and SE "
                            "eigenprobe(-kappa) = 0 at the returned state"})
    return Solution(
        scene=scene, resolution=resolution, meta=meta, points=Xf.copy(), triangles=tf.copy(),
        sample_stress=f.sample_stress, sample_displacement=f.sample_displacement, energy=U,
        realized_tension=realized, reference_planar_energy=U_plane, certificate=cert, branches=(branch,),
        h_across=h_across, rows_needed=ROWS_NEEDED,
        diagnostics={"grip_displacement": grip, "max_abs_zeta": float(np.abs(u[:, 2]).max()),
                     "E_bend": e_bend, "E_gauss": e_gauss, "U_plane": U_plane})


def _dx(X: np.ndarray) -> float:
    """x spacing of the zipper mesh (twice the smallest x step: odd rows are offset by dx/2)."""
    return 2.0 * float(np.min(np.diff(np.unique(np.round(X[:, 0], 12)))))


def solve(scene: Scene, resolution: Resolution) -> Solution:
    """Wrinkled state through SE on the full sheet (:func:`solve_wrinkled`), by mesh continuation: a level
    above ``CONTINUATION_BASE`` starts from the level below's minimum (``start_from``), itself solved the
    same way, where that minimum is converged and wrinkled; otherwise (a flat or failed coarse solve) from
    the seed."""
    if resolution.level <= CONTINUATION_BASE or resolution.triangles is not None:
        return solve_wrinkled(scene, resolution)
    coarse = solve(scene, Resolution(resolution.tier, resolution.level - 1))
    usable = coarse.meta.converged and bool(coarse.meta.extra.get("wrinkled"))
    return solve_wrinkled(scene, resolution, start_from=coarse if usable else None)
