"""Observables, computed the same way from either solver through ``Solution``'s sampling functions.

Definitions (paper, Part II; lengths in W, stresses in Y, s = distance from the clamp, s = L̃/2 − |x|):
  * σ_yy(s, y=0) on the midline and the width average ⟨σ_yy⟩_y(s) (Fig. 2A; Fig. 3B caption),
    both divided by T̃ (the load per width, in units of Y);
  * x* — distance from the clamp where σ_yy(s, 0) changes sign from tension to compression (§III; Fig. 4);
    for the tension-field state, where σ_yy ≥ 0 everywhere, the end of the taut zone on the midline:
    the first s where the smaller principal stress falls below ``TAUT_THRESHOLD``·T;
  * x_max — distance of the maximal transverse compression, peak = max_s(−σ_yy)/T (§III bullet 1);
  * d = |x_max − x*| (Fig. 3C);
  * Δ̃(x) = [u_y(x, −½) − u_y(x, ½)] (Eq. 10) and Φ²_slaving(x) = Δ̃(x) − ν T̃ (Eq. 11);
  * U, the enthalpy (Eq. 1–2), reported as U/T̃² (linear-state invariant).
Each function returns (scalars, profiles): a flat dict of floats, and named 1-D arrays for figures.
"""

from __future__ import annotations

import math
from typing import Callable

import numpy as np
from scipy.optimize import brentq, minimize_scalar

from solvers.api import Solution

__all__ = ["inplane_observables", "solver_diagnostics", "zone_codes", "TAUT_THRESHOLD", "N_S", "PEAK_WINDOW",
           "ZONE_SLACK", "ZONE_WRINKLED", "ZONE_TAUT"]

N_S = 801            # samples along the half length, s ∈ [0, L̃/2]
N_Y = 32             # Gauss–Legendre points across the width for ⟨·⟩_y
TAUT_THRESHOLD = 1e-5  # σ_2 / T below which a midline point of the TFT state counts as not taut
#: Tension-field zone codes (the ``zone_grid`` profile and the stored ``zone`` field): slack, wrinkled, taut.
ZONE_SLACK, ZONE_WRINKLED, ZONE_TAUT = 0, 1, 2

_gy, _gw = np.polynomial.legendre.leggauss(N_Y)
_GY, _GW = 0.5 * _gy, 0.5 * _gw  # nodes/weights on [-1/2, 1/2]


def syy_mid(sol: Solution, s: np.ndarray) -> np.ndarray:
    """σ_yy(s, y = 0)/T̃ on the midline at distances ``s`` from the clamp."""
    L = sol.scene.L
    s = np.atleast_1d(np.asarray(s, dtype=float))
    return sol.sample_stress(L / 2 - s, np.zeros_like(s))[1] / sol.scene.T


def _syy_avg(sol: Solution, s: np.ndarray) -> np.ndarray:
    L = sol.scene.L
    s = np.atleast_1d(np.asarray(s, dtype=float))
    X = np.repeat(L / 2 - s, N_Y)
    Y = np.tile(_GY, s.size)
    syy = sol.sample_stress(X, Y)[1].reshape(s.size, N_Y)
    return syy @ _GW / sol.scene.T


def sigma2_mid(sol: Solution, s: np.ndarray) -> np.ndarray:
    """Smaller principal stress on the midline, divided by T."""
    L = sol.scene.L
    s = np.atleast_1d(np.asarray(s, dtype=float))
    sxx, syy, sxy = sol.sample_stress(L / 2 - s, np.zeros_like(s))
    return (0.5 * (sxx + syy) - np.sqrt(0.25 * (sxx - syy) ** 2 + sxy**2)) / sol.scene.T


def first_crossing(f: Callable[[np.ndarray], np.ndarray], s: np.ndarray, values: np.ndarray,
                    level: float = 0.0) -> float:
    """First s where f goes from above ``level`` to at-or-below it, refined by Brent's method."""
    g = values - level
    idx = np.nonzero((g[:-1] > 0) & (g[1:] <= 0))[0]
    if idx.size == 0:
        return math.nan
    i = int(idx[0])
    if g[i + 1] == 0:
        return float(s[i + 1])
    return float(brentq(lambda t: float(f(np.array([t]))[0]) - level, s[i], s[i + 1], xtol=1e-12))


PEAK_WINDOW = 0.1  # half-width (in W) of the least-squares quadratic fitted around the minimum


def zone_codes(sxx: np.ndarray, syy: np.ndarray, sxy: np.ndarray, tol: float) -> np.ndarray:
    """Zone of each stress sample (Eq. 6): taut where the smaller principal stress σ₂ > ``tol``, wrinkled
    where only the larger σ₁ > ``tol``, slack otherwise; int8 ``ZONE_*`` codes."""
    rad = np.sqrt(0.25 * (sxx - syy) ** 2 + sxy**2)
    s1, s2 = 0.5 * (sxx + syy) + rad, 0.5 * (sxx + syy) - rad
    return np.where(s2 > tol, ZONE_TAUT, np.where(s1 > tol, ZONE_WRINKLED, ZONE_SLACK)).astype(np.int8)


def _argmin_refined(f: Callable[[np.ndarray], np.ndarray], s: np.ndarray,
                    values: np.ndarray) -> tuple[float, float]:
    """Location and value of the minimum of a sampled profile.

    NOTE: a finite-element stress jumps between elements, so the raw minimum of the samples picks up
    the jumps (mesh-scale noise).  Both solvers' profiles are therefore treated alike: a quadratic is
    fitted by least squares to the samples within ±``PEAK_WINDOW`` of the sampled minimum, and its vertex
    is the minimum.  The window is a tenth of the compressed bump's width (≈ 1 W), so the fit's own bias
    (the bump's quartic term) is ≪ 1e-3 of the peak; it falls back to the raw minimum near an end.
    """
    i = int(np.argmin(values))
    win = np.abs(s - s[i]) <= PEAK_WINDOW
    if win.sum() >= 5 and s[i] - PEAK_WINDOW >= s[0] and s[i] + PEAK_WINDOW <= s[-1]:
        c2, c1, c0 = np.polyfit(s[win] - s[i], values[win], 2)
        if c2 > 0:
            t = -c1 / (2 * c2)
            if abs(t) <= PEAK_WINDOW:
                return float(s[i] + t), float(c0 - c1 * c1 / (4 * c2))
    lo, hi = s[max(i - 1, 0)], s[min(i + 1, s.size - 1)]
    if hi <= lo:
        return float(s[i]), float(values[i])
    r = minimize_scalar(lambda t: float(f(np.array([t]))[0]), bounds=(lo, hi), method="bounded",
                        options={"xatol": 1e-10})
    if r.fun <= values[i]:
        return float(r.x), float(r.fun)
    return float(s[i]), float(values[i])


def _delta(sol: Solution, s: np.ndarray) -> np.ndarray:
    """Δ̃ at distance s from the clamp: u_y(x, −½) − u_y(x, ½) (Eq. 10)."""
    L = sol.scene.L
    x = L / 2 - s
    lo = sol.sample_displacement(x, np.full_like(x, -0.5))[1]
    hi = sol.sample_displacement(x, np.full_like(x, 0.5))[1]
    return lo - hi


def _stress_profile_observables(sol: Solution, s: np.ndarray, tag: str, f: Callable, out: dict,
                                prof: dict) -> None:
    vals = f(s)
    prof[f"sigma_yy_{tag}"] = vals
    if sol.scene.state == "tension_field":
        sig2 = sigma2_mid(sol, s)
        prof["sigma_2_mid"] = sig2
        x_star = (first_crossing(lambda t: sigma2_mid(sol, t), s, sig2, TAUT_THRESHOLD) if tag == "mid"
                  else math.nan)
    else:
        x_star = first_crossing(f, s, vals)
    x_max, vmin = _argmin_refined(f, s, vals)
    out[f"x_star_{tag}"] = x_star
    out[f"x_max_{tag}"] = x_max
    out[f"peak_compression_{tag}"] = -vmin
    out[f"d_{tag}"] = abs(x_max - x_star) if math.isfinite(x_star) else math.nan


def inplane_observables(sol: Solution) -> tuple[dict[str, float], dict[str, np.ndarray]]:
    """Observables of an in-plane state (planar, tension-field): see the module docstring."""
    sc = sol.scene
    s = np.linspace(0.0, sc.L / 2, N_S)
    out: dict[str, float] = {}
    prof: dict[str, np.ndarray] = {"s": s}
    _stress_profile_observables(sol, s, "mid", lambda t: syy_mid(sol, t), out, prof)
    _stress_profile_observables(sol, s, "avg", lambda t: _syy_avg(sol, t), out, prof)
    delta = _delta(sol, s)
    prof["delta"] = delta
    prof["phi2_slaving"] = delta - sc.nu * sc.T
    out["delta_center"] = float(_delta(sol, np.array([sc.L / 2]))[0])
    out["delta_center_over_T"] = out["delta_center"] / sc.T
    out["delta_center_over_nuT"] = out["delta_center"] / (sc.nu * sc.T) if sc.nu > 0 else math.nan
    out["phi2_slaving_center"] = out["delta_center"] - sc.nu * sc.T
    out["U"] = float(sol.energy) if sol.energy is not None else math.nan
    out["U_over_T2"] = out["U"] / sc.T**2
    rt = sol.realized_tension
    out["realized_tension_over_T"] = float(rt) / sc.T if rt is not None else math.nan
    # compression-free check and zones over the whole sheet (a quarter suffices by mirror symmetry,
    # but the sampling is solver-independent so we sample the full sheet)
    X, Y = np.meshgrid(np.linspace(-sc.L / 2, sc.L / 2, 321), np.linspace(-0.5, 0.5, 41))
    sxx, syy, sxy = sol.sample_stress(X.ravel(), Y.ravel())
    rad = np.sqrt(0.25 * (sxx - syy) ** 2 + sxy**2)
    s1, s2 = 0.5 * (sxx + syy) + rad, 0.5 * (sxx + syy) - rad
    out["min_principal_over_T"] = float(s2.min() / sc.T)
    tol = TAUT_THRESHOLD * sc.T
    out["taut_fraction"] = float(np.mean(s2 > tol))
    out["wrinkled_fraction"] = float(np.mean((s1 > tol) & (s2 <= tol)))
    out["slack_fraction"] = float(np.mean(s1 <= tol))
    if sc.state == "tension_field":  # the zones map: 0 slack, 1 wrinkled, 2 taut, on the sampling grid
        prof["zone_grid"] = zone_codes(sxx, syy, sxy, tol).reshape(X.shape)
        prof["zone_grid_extent"] = np.array([-sc.L / 2, sc.L / 2, -0.5, 0.5])
    if sc.state == "tension_field":
        _foot_observables(sc.nu * sc.T, s, prof["phi2_slaving"], out, prof)
    for k, v in sol.profiles.items():
        prof[f"solver_{k}_x"], prof[f"solver_{k}"] = np.asarray(v[0]), np.asarray(v[1])
    out.update(solver_diagnostics(sol))
    if sol.reference_planar_energy is not None:
        out["U_plane"] = float(sol.reference_planar_energy)
        if sc.state == "tension_field" and out["U_plane"] != 0:
            # Eq. 7: the energy the relaxation gains over the planar state on the same mesh, per |U_plane|
            out["energy_gain_fraction"] = (out["U_plane"] - out["U"]) / abs(out["U_plane"])
            out["energy_gain"] = out["U_plane"] - out["U"]
    if sol.confinement is not None and sc.state == "tension_field":
        # a solver that measures the wasted length directly (Eq. 9)
        phi2 = out["phi2_direct_center"] = float(sol.confinement(np.array([0.0]))[0])
        out["phi2_center"] = phi2  # the TFT limit of the wrinkled state's Eq. 9 measurement
        out["phi_center"] = math.sqrt(phi2) if phi2 >= 0 else math.nan
        slav = out["phi2_slaving_center"]
        out["slaving_mismatch"] = (phi2 - slav) / slav if slav > 0 else math.nan
        out["strain_gap_over_nuT"] = (out["delta_center"] - phi2) / (sc.nu * sc.T) if sc.nu > 0 else math.nan
    return out, prof


def solver_diagnostics(sol: Solution) -> dict[str, float]:
    """A solver's free diagnostics as ``solver_<name>`` columns: they can never replace an observable."""
    out: dict[str, float] = {}
    for k, v in sol.diagnostics.items():
        if isinstance(v, (bool, int, float, np.integer, np.floating)):
            out[f"solver_{k}"] = float(v)
    return out


def _foot_observables(nuT: float, s: np.ndarray, phi2: np.ndarray, out: dict, prof: dict) -> None:
    """Exponents of Φ²_TFT and Φ′² against the distance from the end of the wrinkled zone (§II.C, §V.B).

    The zone end s_w is the first s where Φ²_slaving rises above 1e-3 of its centre value; the fit
    window is s − s_w ∈ [0.02, 0.3] W (a boundary layer resolved by ≥ ~10 samples at N_S = 801).
    """
    center = phi2[-1]
    out["phi2_foot_exponent"] = math.nan
    out["phi2_foot_exponent_stderr"] = math.nan
    out["phiprime2_exponent"] = math.nan
    out["phiprime2_exponent_stderr"] = math.nan
    if not center > 0:
        return
    above = np.nonzero(phi2 > 1e-3 * center)[0]
    if above.size == 0:
        return
    s_w = s[above[0]]
    out["wrinkle_zone_start"] = float(s_w)
    dist = s - s_w
    win = (dist >= 0.02) & (dist <= 0.3) & (phi2 > 0)
    if win.sum() < 5:
        return
    from repro.fit import FitRefused, fit_power_law

    try:
        f = fit_power_law(dist[win], phi2[win])
        out["phi2_foot_exponent"], out["phi2_foot_exponent_stderr"] = f.value, f.stderr
        dphi2 = np.gradient(phi2, s)
        phip2 = dphi2**2 / (4 * np.maximum(phi2, 1e-300))
        g = fit_power_law(dist[win], np.maximum(phip2[win], 1e-300))
        out["phiprime2_exponent"], out["phiprime2_exponent_stderr"] = g.value, g.stderr
    except FitRefused:
        pass
