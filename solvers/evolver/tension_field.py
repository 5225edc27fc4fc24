r"""Tension-field (ε = 0) state of the stretched ribbon, solved by Surface Evolver as the paper did.

Model (Xin & Davidovitch, Part II, Sec. II.B–C, IV, App. A): SE's ``linear_elastic`` energy of the 3D sheet
(u_x, u_y, ζ), **no bending energy**, clamps as in :mod:`solvers.evolver.datafile` (ζ = 0 there), started from
a randomly perturbed planar state; compression is relaxed by mesh-scale folds, the macroscale fields
converge (Sec. IV).

Symmetry (as dmesh): the mesh, clamps and load are invariant under x → −x and y → −y, so a critical point
of U on the mirror-symmetric subspace (u_x odd in x, u_y odd in y, ζ even in both) is a critical point of
the full U (principle of symmetric criticality, Palais 1979).  SE minimizes on the quarter [0, L̃/2] × [0, ½]
(mirror constraints x = 0, y = 0; U = 4 U_quarter), then the expanded state is checked on the **full**
sheet by a second SE run: the recomputed gradient (Eq. R1 of :mod:`solvers.evolver.fields`) and SE's
``eigenprobe`` inertia count of the full Hessian (Sylvester: no eigenvalue below −κ).  If the symmetric
state is unstable there, SE goes on minimizing on the full sheet from it.  So the quarter is exact for the
critical point and the certificate is full-space.

SE run (``hessian_normal off``; the Euclidean metric — NOTE: SE 2.70 refuses ``linear_metric`` with an
optimizing parameter, "ERROR 2444: linear_metric not working with optimizing parameters", so the
Hessian's eigenvalues are per unit vertex displacement, not per unit area: dmesh's κ (mass-weighted,
Y/W²) becomes κ_E = κ · m̄, m̄ = the mean lumped vertex area of the mesh):
    repeat: ``eigenprobe −κ``; if eigenneg > 0: ``saddle`` (line search along the lowest eigenvector);
            ``hessian_seek`` (line search along the Newton direction);
    until U changes by ≤ 1e-13 |U| in 3 successive rounds with eigenneg = 0.
NOTE: the flat state is a saddle (σ_yy < 0 near the clamps); ``hessian``/``hessian_seek`` alone stall on
it (measured: 40 ``hessian_seek`` at ci −1 end at a residual 5e-4, 2·10⁻⁶ of the fold gain), so
``saddle`` is what leaves it.  κ = nc_rtol · T̃/h² as dmesh, κ_E = κ m̄.
NOTE: this state runs the double-precision build: its gradient tolerance (rtol = 1e-8, as dmesh) is above
the double build's grip floor (≈ 1e-9), and SE's ``saddle`` costs ≈ 4× more in the long-double build.

Cost (benchmarks/RESULTS_se.md, 2 shared cores): ci −1 1.7 s, ci 0 10 s, ci +1 90 s wall (1.0, 6.6, 62 s
CPU; continuation chain included), 2.5–4× dmesh; ci +2 did not finish inside the 900 s ``time_limit``
(reported ``converged=False``, "timed out").  On ci −1 … +1 SE reaches the same fold state as dmesh
(U to 13 digits, Φ²(0) to 7e-7).  From a random start instead of continuation ci +1 does not converge in
400 rounds.

Reported fields as dmesh's tension field: second Piola–Kirchhoff stress per facet (vertex averaged),
displacements, ``confinement(x)`` = Φ²(x) of Eq. (P1) measured from the folds (transverse arclength minus
its planar projection, slab |x − x₀| ≤ 0.05 W), ``reference_planar_energy`` = SE's planar U on the same
quarter mesh × 4.
"""

from __future__ import annotations

import math
import time

import numpy as np

from solvers.api import MinimumCertificate, Resolution, Scene, Solution, SolveMeta
from solvers.evolver.datafile import SheetModel, write_datafile
from solvers.evolver.fields import fields, residual
from solvers.evolver.kinematics import confinement_density
from solvers.evolver.mesh import TOL, mirror_quarter, quarter_mesh
from solvers.evolver.planar import solve_planar
from solvers.evolver.runner import EvolverRun, grip_pdelta, require_evolver, run_evolver
from solvers.evolver.scripts import PRELUDE, dump_vertices

__all__ = ["SLAB", "expand", "minimize_script", "probe_script", "solve", "solve_tension_field"]

#: Slab width (units of W) of the x-averages of Φ²(x) and Δ̃(x) (as dmesh).
SLAB = 0.1
PRECISION = "double"
#: Coarsest nominal mesh size (units of W) used as a continuation start: ci −1 (h = 0.083) folds, ci −2
#: (h = 0.165) does not (the planar state is a stable discrete minimum there; measured, as dmesh).
FOLD_H = 0.1


def coarser_foldable(resolution: Resolution, L: float) -> Resolution | None:
    """The next coarser level of the same tier if its mesh can fold (h ≤ FOLD_H), else None."""
    if resolution.level <= -6:
        return None
    c = Resolution(resolution.tier, resolution.level - 1)
    return c if c.h(L) <= FOLD_H else None


def prolong(Xq: np.ndarray, uq: np.ndarray, coarse: Solution, L: float) -> np.ndarray:
    """Start on the quarter mesh ``Xq`` from a converged coarser state (mesh continuation), keeping the
    seeded ζ₀ of ``uq``: the coarse (u_x, u_y) interpolated; ζ += the coarse fold envelope |ζ_c| as this
    mesh's row-alternating zigzag, (dy/dy_c)|ζ_c|(−1)^j on vertex row j, which keeps Φ² ≈ 2ζ²/dy².
    NOTE: only the start uses that observation of the converged folds (row-alternating under a smooth
    envelope, as dmesh found); SE's minimization and the full-space check decide the state."""
    from solvers.evolver.mesh import Locator

    u = uq.copy()
    Xc = coarse.points
    uc = coarse.sample_displacement(Xq[:, 0], Xq[:, 1]).T
    zc = np.abs(coarse.sample_displacement(Xc[:, 0], Xc[:, 1])[2])
    env = Locator.build(Xc, coarse.triangles).interpolate(zc, Xq[:, 0], Xq[:, 1])[0]
    dy = float(np.mean(np.diff(np.unique(np.round(Xq[:, 1], 12)))))
    dyc = float(np.mean(np.diff(np.unique(np.round(Xc[Xc[:, 1] >= -TOL, 1], 12)))))
    j = np.round(Xq[:, 1] / dy).astype(np.int64)
    u[:, :2] = uc[:, :2]
    u[:, 2] += env * (dy / dyc) * np.where(j % 2 == 0, 1.0, -1.0)
    u[np.abs(Xq[:, 0] - 0.5 * L) < TOL, 2] = 0.0
    return u


def expand(Xq: np.ndarray, uq: np.ndarray, Xf: np.ndarray) -> np.ndarray:
    """Mirror a quarter displacement onto the full mesh: u_x odd in x, u_y odd in y, ζ even in both."""
    from scipy.spatial import cKDTree

    d, idx = cKDTree(Xq).query(np.abs(Xf))
    if d.max() > 1e-9:
        raise ValueError("full mesh is not the mirror image of the quarter mesh")
    u = uq[idx].copy()
    u[:, 0] *= np.sign(Xf[:, 0])
    u[:, 1] *= np.sign(Xf[:, 1])
    return u


def minimize_script(max_iter: int, kappa: float, rel_tol: float = 1e-13, n_still: int = 3) -> str:
    """The saddle / hessian_seek loop of the module docstring; prints ``ITER k U ΔU eigenneg``."""
    return (
        "nstill := 0\n"
        f"for ( itn := 1 ; itn <= {max_iter} ; itn++ ) {{ e0 := total_energy; eigenprobe {-kappa!r}; "
        "nneg := eigenneg; if nneg > 0 then saddle; hessian_seek; de := e0 - total_energy; "
        f'printf "ITER %d %.17g %.17g %d\\n", itn, total_energy, de, nneg; '
        f"if nneg == 0 and abs(de) <= {rel_tol!r}*abs(total_energy) then nstill := nstill + 1 "
        "else nstill := 0; "
        f"if nstill >= {n_still} then break; }};\n"
    )


def probe_script(kappa: float) -> str:
    """Inertia counts of the Hessian below −κ and below 0: ``EIG n(<−κ) n(<0) n(=0) n(>0)``."""
    return (f"eigenprobe {-kappa!r}\nnk := eigenneg\neigenprobe 0\n"
            'printf "EIG %d %d %d %d\\n", nk, eigenneg, eigenzero, eigenpos\n')


def _model(X: np.ndarray, tri: np.ndarray, u: np.ndarray, scene: Scene, quarter: bool) -> SheetModel:
    return SheetModel(X, tri, u, scene.L, scene.nu, scene.T, scene.loading, scene.clamp, quarter,
                      planar=False, pdelta=grip_pdelta(PRECISION))


def _run(m: SheetModel, body: str, timeout: float) -> EvolverRun:
    script = (PRELUDE + body + 'printf "RESULT %.17g %.17g\\n", total_energy, grip\n' + dump_vertices()
              + "quit\n")
    return run_evolver(write_datafile(m), script, m.X.shape[0], timeout, precision=PRECISION)


def _slab_average(X: np.ndarray, tri: np.ndarray, area: np.ndarray, w: np.ndarray, x0: float) -> float:
    xc = X[tri, 0].mean(axis=1)
    sel = np.abs(xc - x0) <= 0.5 * SLAB
    return float(np.sum(area[sel] * w[sel]) / np.sum(area[sel]))


def solve_tension_field(scene: Scene, resolution: Resolution, *, amplitude: float = 1e-3, rtol: float = 1e-8,
                        nc_rtol: float = 1e-6, max_iter: int = 400, time_limit: float = 900.0,
                        start: str = "continuation") -> Solution:
    """Zero-bending state through SE (module docstring).

    Parameters
    ----------
    amplitude : a₀ of the start ζ₀ = a₀ h ξ, ξ uniform in [−1, 1] per vertex (seed ``scene.seed``).
    rtol : ‖∇U‖₂ ≤ rtol · (clamp force) on the full sheet (Eq. R1).
    nc_rtol : κ = nc_rtol · T̃/h² (per unit area); Euclidean eigenvalues above −κ m̄ count as stable.
    max_iter, time_limit : bounds on SE's rounds (per phase) and the wall time (s) of all runs together.
    start : "random" (planar state + ζ₀) or "continuation" (default: first the next coarser level, down to
        the coarsest with h ≤ FOLD_H, which starts "random"; its state prolonged (:func:`prolong`) + ζ₀;
        falls back to "random" if that level did not converge or fold).
    """
    require_evolver(PRECISION)
    t0 = time.perf_counter()
    if scene.state != "tension_field":
        raise ValueError(f"solvers.evolver.tension_field solves state 'tension_field', got {scene.state!r}")
    if start not in ("continuation", "random"):
        raise ValueError(f"start must be 'continuation' or 'random', got {start!r}")
    coarse: Solution | None = None
    coarse_res = coarser_foldable(resolution, scene.L) if start == "continuation" else None
    if coarse_res is not None:
        coarse = solve_tension_field(scene, coarse_res, amplitude=amplitude, rtol=rtol, nc_rtol=nc_rtol,
                                     max_iter=max_iter, time_limit=time_limit, start="continuation")
        if not (coarse.meta.converged and coarse.meta.extra.get("folded")):
            coarse = None
    t_coarse = time.perf_counter() - t0
    n_budget = resolution.n_triangles(scene.L)
    h = resolution.h(scene.L)
    Xq, tq = quarter_mesh(scene.L, n_budget)
    Xf, tf = mirror_quarter(Xq, tq)
    kappa = nc_rtol * scene.T / h**2 * (0.5 * scene.L / Xq.shape[0])  # κ_E = κ · (quarter area / n_vertices)
    planar = solve_planar(scene.replace(state="planar", eps=0.0), resolution, mesh=(Xq, tq))
    U_plane = float(planar.energy)
    uq = planar.sample_displacement(Xq[:, 0], Xq[:, 1]).T.copy()
    rng = np.random.default_rng(scene.seed)
    uq[:, 2] = amplitude * h * rng.uniform(-1.0, 1.0, Xq.shape[0])
    uq[np.abs(Xq[:, 0] - 0.5 * scene.L) < TOL, 2] = 0.0
    if coarse is not None:
        uq = prolong(Xq, uq, coarse, scene.L)

    def left() -> float:
        return max(time_limit - (time.perf_counter() - t0), 5.0)

    phases: list[dict] = []

    mq = _model(Xq, tq, uq, scene, quarter=True)
    run_q = _run(mq, minimize_script(max_iter, kappa), left())
    phases.append(_phase("quarter", run_q))
    if run_q.displacements is None:
        return _failed(scene, resolution, run_q, phases, t0, U_plane)
    uf = expand(Xq, run_q.displacements, Xf)
    mf = _model(Xf, tf, uf, scene, quarter=False)
    run_c = _run(mf, probe_script(kappa), left())
    phases.append(_phase("full-space check", run_c))
    eig = run_c.last("EIG")
    if eig is None:
        return _failed(scene, resolution, run_c, phases, t0, U_plane)
    continued = int(eig[0]) > 0
    if continued:
        # NOTE: symmetric critical point unstable to a non-symmetric mode: continue on the full sheet.
        run_f = _run(mf, minimize_script(max_iter, kappa) + probe_script(kappa), left())
        phases.append(_phase("full continuation", run_f))
        if run_f.displacements is None or run_f.last("EIG") is None:
            return _failed(scene, resolution, run_f, phases, t0, U_plane)
        uf, eig, last_run = run_f.displacements, run_f.last("EIG"), run_f
    else:
        last_run = run_q
    n_below, n_neg = int(eig[0]), int(eig[1])
    mf = _model(Xf, tf, uf, scene, quarter=False)
    rel_res, realized = residual(mf, uf)
    U_full = float(run_c.last("RESULT")[0]) if not continued else float(last_run.last("RESULT")[0])
    iters = last_run.lines["ITER"]
    stalled = len(iters) >= 3 and all(int(r[3]) == 0 and abs(float(r[2])) <= 1e-13 * abs(float(r[1]))
                                      for r in iters[-3:])
    converged = bool(stalled and rel_res <= rtol and n_below == 0)
    msg = "converged" if converged else (
        f"not converged: energy still (3 rounds ≤ 1e-13|U|, no eigenvalue < −κ) = {stalled}, "
        f"recomputed |grad U| / force = {rel_res:.2e} (tol {rtol:.0e}), eigenvalues < −κ: {n_below}"
        + (", timed out" if last_run.timed_out else ""))
    f = fields(Xf, tf, uf, scene.nu, quarter=False)
    w_arc, w_eq9 = confinement_density(f.H)
    S3 = f.S3
    s_min = 0.5 * (S3[:, 0] + S3[:, 1]) - np.sqrt((0.5 * (S3[:, 0] - S3[:, 1])) ** 2 + S3[:, 2] ** 2)
    area_w = f.area / f.area.sum()
    top = np.flatnonzero((np.abs(Xf[:, 1] - 0.5) < TOL) & (np.abs(Xf[:, 0]) <= 0.5 * SLAB))
    bot = np.flatnonzero((np.abs(Xf[:, 1] + 0.5) < TOL) & (np.abs(Xf[:, 0]) <= 0.5 * SLAB))
    delta_center = float(uf[bot, 1].mean() - uf[top, 1].mean())
    nb = max(1, round(scene.L / SLAB))
    xs = np.linspace(-0.5 * scene.L, 0.5 * scene.L, nb + 1)
    xs = 0.5 * (xs[1:] + xs[:-1])
    phi2 = np.array([_slab_average(Xf, tf, f.area, w_arc, float(x)) for x in xs])
    folded = bool(np.abs(uf[:, 2]).max() > 10.0 * max(amplitude, 1e-3) * h)
    cert = MinimumCertificate(gradient_norm=rel_res, n_negative=n_below,
                              symmetry="quarter, ζ even-even" + (" then full" if continued else ""),
                              certified=bool(rel_res <= rtol and n_below == 0),
                              note=f"SE eigenprobe on the full sheet: {n_below} eigenvalues < −κ = "
                                   f"{-kappa:.3e}, {n_neg} < 0 (Euclidean metric, κ_E = κ m̄)")
    meta = SolveMeta(
        solver="evolver", converged=converged, iterations=int(sum(len(p["iters"]) for p in phases)),
        residual=rel_res, n_dofs=int(3 * Xf.shape[0] + (scene.loading == "load")),
        wall_time=time.perf_counter() - t0, message=msg,
        extra={"domain": "full", "symmetry": "quarter", "full_continuation": continued,
               "n_triangles_mesh": int(tf.shape[0]), "n_triangles_budget": int(n_budget),
               "nc_tol_euclidean": kappa, "n_below_minus_kappa": n_below, "n_negative": n_neg,
               "phases": [{k: v for k, v in p.items() if k != "iters"} for p in phases],
               "energy_history": [float(r[1]) for p in phases for r in p["iters"]],
               "U_plane": U_plane, "planar_converged": bool(planar.meta.converged), "folded": folded,
               "perturbation_amplitude": amplitude,
               "start": "continuation" if coarse is not None else "random",
               "start_from": coarse.resolution.key() if coarse is not None else None, "start_wall": t_coarse,
               "se_binary": last_run.extra.get("binary"),
               "stress_measure": "second Piola-Kirchhoff S = C:E (per flat facet)",
               "criterion": "U still to 1e-13|U| for 3 rounds with no eigenvalue < -kappa, recomputed "
                            "||grad U||_2 <= rtol * 2 T W, SE eigenprobe(-kappa) on the full sheet = 0"},
    )
    return Solution(
        scene=scene, resolution=resolution, meta=meta, points=Xf.copy(), triangles=tf.copy(),
        sample_stress=f.sample_stress, sample_displacement=f.sample_displacement, energy=U_full,
        realized_tension=realized, reference_planar_energy=U_plane, certificate=cert,
        confinement=lambda x: np.array([_slab_average(Xf, tf, f.area, w_arc, float(x0))
                                        for x0 in np.atleast_1d(x)]),
        diagnostics={"phi2_direct_center": _slab_average(Xf, tf, f.area, w_arc, 0.0),
                     "phi2_eq9_center": _slab_average(Xf, tf, f.area, w_eq9, 0.0),
                     "delta_center": delta_center, "slaving_center": delta_center - scene.nu * scene.T,
                     "min_principal_stress_over_T": float(s_min.min() / scene.T),
                     "mean_abs_compression_over_T": float(np.sum(area_w * np.maximum(-s_min, 0.0)) / scene.T),
                     "U_plane": U_plane, "grip_displacement": float(last_run.last("RESULT")[1]),
                     "max_abs_zeta": float(np.abs(uf[:, 2]).max()),
                     "se_cpu": float(sum(p["cpu"] for p in phases))},
        profiles={"phi2_direct": (xs, phi2)},
    )


def _phase(name: str, run: EvolverRun) -> dict:
    return {"name": name, "wall": run.wall_time, "cpu": float(run.extra.get("cpu_time", math.nan)),
            "rounds": len(run.lines["ITER"]), "timed_out": run.timed_out, "iters": run.lines["ITER"]}


def _failed(scene: Scene, resolution: Resolution, run: EvolverRun, phases: list[dict], t0: float,
            U_plane: float) -> Solution:
    why = "timed out" if run.timed_out else f"evolver exited {run.returncode} without a result"
    meta = SolveMeta("evolver", False, int(sum(len(p["iters"]) for p in phases)), math.nan, 0,
                     time.perf_counter() - t0, f"not converged: {why}",
                     {"phases": [{k: v for k, v in p.items() if k != "iters"} for p in phases],
                      "stdout_tail": run.stdout_tail[-1500:]})
    return Solution(scene=scene, resolution=resolution, meta=meta, reference_planar_energy=U_plane)


def solve(scene: Scene, resolution: Resolution) -> Solution:
    """Tension-field state through SE (quarter-sheet minimization, full-sheet check); see
    :func:`solve_tension_field`."""
    return solve_tension_field(scene, resolution)
