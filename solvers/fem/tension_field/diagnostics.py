"""Solver-private diagnostics of the tension-field state (``Solution.diagnostics`` and ``profiles``).

Some duplicate harness observables (``repro/observables/inplane.py``, computed from the sampling
functions the same way for every solver); the harness stores these under a ``solver_`` prefix.
Definitions (Xin & Davidovitch, Part II, Sec. II.B–C, Eqs. 8–11): x_star (first zero, from the clamp,
of the Hookean trial σ_yy(x, 0) = (ε_yy + ν ε_xx)/(1−ν²), which is the relaxed σ_yy where the midline
is taut and ≤ 0 where it is wrinkled; mean of both clamps), x_star_plane (the same for the planar
state on the same mesh), sigma_min_over_T (min principal relaxed stress over the quadrature points /
T̃; ≥ 0 by construction), compression_violation = max(0, −sigma_min_over_T), taut/wrinkled/slack_fraction
(quadrature-weighted areas), Delta_0 = Δ̃(0) (Eq. 10), Phi2_slaving_0 = Δ̃(0) − ν T̃ (Eq. 11),
Phi2_strain_0 = ∫ −(ε − ε_el)_yy dy at x = 0 (the wasted transverse length from the wrinkling strain,
Eq. 9 with ½(∂_yζ)² = ε_el,yy − ∂_y u_y); U and U_plane are filled by the caller.
Profiles: "Delta", "Delta_plane", "Phi2_slaving", "Phi2_strain" (= "phi2_direct") on 401 points in x,
and "zone_map": (element index, regime code at the centroid: 0 slack, 1 wrinkled, 2 taut;
``relaxed.REGIME_NAMES``).
"""

from __future__ import annotations

import numpy as np
from skfem import MeshTri

from solvers.api import Scene
from solvers.fem import relaxed
from solvers.fem.relaxed_problem import RelaxedProblem
from solvers.fem.sampling import MirroredEvaluator, PointEvaluator

__all__ = ["first_zero_from_clamp", "tension_field_diagnostics"]


def first_zero_from_clamp(x: np.ndarray, s: np.ndarray) -> float:
    """Distance from the clamp x[0] to the first sign change (+ → ≤ 0) of s along x (linear interp.).

    ``x`` runs from the clamp inwards.  Returns nan if s stays positive.
    """
    neg = np.flatnonzero(s <= 0.0)
    if neg.size == 0 or neg[0] == 0:
        return float("nan")
    k = neg[0]
    x0, x1, s0, s1 = x[k - 1], x[k], s[k - 1], s[k]
    xz = x0 + (x1 - x0) * s0 / (s0 - s1)
    return float(abs(xz - x[0]))


def tension_field_diagnostics(
    scene: Scene,
    problem: RelaxedProblem,
    u: np.ndarray,
    u_plane: np.ndarray,
    ev: PointEvaluator | MirroredEvaluator,
    sheet: MeshTri,
    n_x: int = 401,
    n_y: int = 101,
) -> tuple[dict[str, float], dict[str, tuple[np.ndarray, np.ndarray]]]:
    """Scalars and profiles of the relaxed solution u (full DOFs) and the planar one u_plane.

    ``ev`` evaluates on the full sheet; ``sheet`` is the full-sheet mesh of the zone map.
    """
    nu, T, L = scene.nu, scene.T, scene.L
    half = L / 2.0
    # --- x*: first zero, from each clamp, of the Hookean trial σ_yy(x, 0) = (ε_yy + ν ε_xx)/(1−ν²)
    # (positive exactly where the midline is taut; = the relaxed σ_yy there; ≤ 0 where wrinkled).
    xs = np.linspace(half, 0.0, 8001)
    xstar = {}
    for name, uu in (("tft", u), ("plane", u_plane)):
        vals = []
        for sgn in (1.0, -1.0):
            _, gr = ev(uu, sgn * xs, np.zeros_like(xs))
            gam = relaxed.engineering_strain(gr)
            vals.append(first_zero_from_clamp(sgn * xs, relaxed.hooke_stress(gam, nu)[1]))
        xstar[name] = 0.5 * (vals[0] + vals[1])
    # --- regimes and compression check at the quadrature points
    gam_q = problem.strain(u)
    reg = relaxed.classify(gam_q, nu)
    dx = problem.dx
    area = float(dx.sum())
    sig_q = relaxed.stress(gam_q, nu)
    # minor principal stress: principal values of σ via the same routine (σ_xy doubled)
    _, s2, _, _ = relaxed.principal_strains(np.stack([sig_q[0], sig_q[1], 2.0 * sig_q[2]]))
    sig_min = float(s2.min())
    gam_p = problem.strain(u_plane)
    sp_ = relaxed.hooke_stress(gam_p, nu)
    _, s2p, _, _ = relaxed.principal_strains(np.stack([sp_[0], sp_[1], 2.0 * sp_[2]]))
    # --- profiles on a grid in x: Δ̃(x), Φ² from slaving and from the wrinkling strain
    xg = np.linspace(-half, half, n_x)
    ytop = np.full_like(xg, 0.5)
    uv_bot, _ = ev(u, xg, -ytop)
    uv_top, _ = ev(u, xg, ytop)
    Delta = uv_bot[1] - uv_top[1]
    uvp_bot, _ = ev(u_plane, xg, -ytop)
    uvp_top, _ = ev(u_plane, xg, ytop)
    Delta_plane = uvp_bot[1] - uvp_top[1]
    yg = np.linspace(-0.5, 0.5, n_y)
    XX, YY = np.meshgrid(xg, yg, indexing="ij")
    _, gr = ev(u, XX.ravel(), YY.ravel())
    gam = relaxed.engineering_strain(gr)
    wasted = -(gam - relaxed.elastic_strain(gam, nu))[1].reshape(n_x, n_y)  # = ½⟨(∂_yζ)²⟩ ≥ 0
    Phi2_strain = np.trapezoid(wasted, yg, axis=1)
    # element zone map: regime at the element centroid
    cent = sheet.p[:, sheet.t].mean(axis=1)
    _, grc = ev(u, cent[0], cent[1])
    zone = relaxed.classify(relaxed.engineering_strain(grc), nu).astype(float)
    i0 = n_x // 2
    scalars = {
        "x_star": xstar["tft"],
        "x_star_plane": xstar["plane"],
        "U": float("nan"),  # filled by the caller
        "sigma_min_over_T": sig_min / T,
        "sigma_min_plane_over_T": float(s2p.min()) / T,
        "compression_violation": max(0.0, -sig_min) / T,
        "taut_fraction": float(dx[reg == relaxed.TAUT].sum()) / area,
        "wrinkled_fraction": float(dx[reg == relaxed.WRINKLED].sum()) / area,
        "slack_fraction": float(dx[reg == relaxed.SLACK].sum()) / area,
        "Delta_0": float(Delta[i0]),
        "Delta_plane_0": float(Delta_plane[i0]),
        "Phi2_slaving_0": float(Delta[i0] - nu * T),
        "Phi2_strain_0": float(Phi2_strain[i0]),
    }
    profiles = {
        "Delta": (xg, Delta),
        "Delta_plane": (xg, Delta_plane),
        "Phi2_slaving": (xg, Delta - nu * T),
        "Phi2_strain": (xg, Phi2_strain),
        "phi2_direct": (xg, Phi2_strain),
        "zone_map": (np.arange(zone.size, dtype=float), zone),
    }
    return scalars, profiles
