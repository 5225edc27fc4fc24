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
  * U, the enthalpy (Eq. 1–2), reported as U/T̃² (linear-state invariant);
  * buckling: ε_c, the gap to the next mode, the mode's transverse wavelength at its peak, the distance of
    its peak from the clamp, its parity, and the fraction of ∫ζ² inside the compressed zones.
Each function returns (scalars, profiles): a flat dict of floats, and named 1-D arrays for figures.
"""

from __future__ import annotations

import math
from typing import Callable

import numpy as np
from scipy.optimize import brentq, minimize_scalar

from solvers.api import Solution

__all__ = ["observe", "inplane_observables", "buckling_observables", "TAUT_THRESHOLD", "N_S",
           "COMPRESSED_ZONE_FRACTION", "PEAK_WINDOW"]

N_S = 801            # samples along the half length, s ∈ [0, L̃/2]
N_Y = 32             # Gauss–Legendre points across the width for ⟨·⟩_y
TAUT_THRESHOLD = 1e-5  # σ_2 / T below which a midline point of the TFT state counts as not taut
COMPRESSED_ZONE_FRACTION = 0.1  # the compressed zone ends where −σ_yy(s,0) falls below 10 % of its peak

_gy, _gw = np.polynomial.legendre.leggauss(N_Y)
_GY, _GW = 0.5 * _gy, 0.5 * _gw  # nodes/weights on [-1/2, 1/2]


def _syy_mid(sol: Solution, s: np.ndarray) -> np.ndarray:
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


def _sigma2_mid(sol: Solution, s: np.ndarray) -> np.ndarray:
    """Smaller principal stress on the midline, divided by T."""
    L = sol.scene.L
    s = np.atleast_1d(np.asarray(s, dtype=float))
    sxx, syy, sxy = sol.sample_stress(L / 2 - s, np.zeros_like(s))
    return (0.5 * (sxx + syy) - np.sqrt(0.25 * (sxx - syy) ** 2 + sxy**2)) / sol.scene.T


def _first_crossing(f: Callable[[np.ndarray], np.ndarray], s: np.ndarray, values: np.ndarray,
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


def _argmin_refined(f: Callable[[np.ndarray], np.ndarray], s: np.ndarray, values: np.ndarray) -> tuple[float, float]:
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
        sig2 = _sigma2_mid(sol, s)
        prof["sigma_2_mid"] = sig2
        x_star = _first_crossing(lambda t: _sigma2_mid(sol, t), s, sig2, TAUT_THRESHOLD) if tag == "mid" else math.nan
    else:
        x_star = _first_crossing(f, s, vals)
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
    _stress_profile_observables(sol, s, "mid", lambda t: _syy_mid(sol, t), out, prof)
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
        prof["zone_grid"] = np.where(s2 > tol, 2, np.where(s1 > tol, 1, 0)).reshape(X.shape).astype(np.int8)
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
    if sol.confinement is not None and sc.state == "tension_field":
        # a solver that measures the wasted length directly (Eq. 9)
        phi2 = out["phi2_direct_center"] = float(sol.confinement(np.array([0.0]))[0])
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


def buckling_observables(sol: Solution, planar_profile: dict[str, np.ndarray] | None = None
                         ) -> tuple[dict[str, float], dict[str, np.ndarray]]:
    """Observables of the buckling spectrum (Part I; §I, §II.A, Fig. 9)."""
    sc, sp = sol.scene, sol.spectrum
    assert sp is not None, "buckling solution without a spectrum"
    vals = np.asarray(sp.values, dtype=float)
    if vals.size == 0:  # no mode found (the solver says why, and is not converged): nothing to measure
        return {"eps_c": math.nan, "n_modes_found": 0.0}, {"eigenvalues": vals}
    out: dict[str, float] = {"eps_c": float(vals[0]), "n_modes_found": float(vals.size)}
    out["eps_c2"] = float(vals[1]) if vals.size > 1 else math.nan
    out["mode_gap"] = float(1.0 - vals[1] / vals[0]) if vals.size > 1 else math.nan
    # transverse thickness t_c/W at which T̃ = T̃_c: ε_c = (t/W)²/(12(1−ν²)T̃)
    out["t_over_W_c"] = math.sqrt(12.0 * (1.0 - sc.nu**2) * vals[0] * sc.T) if vals[0] > 0 else math.nan
    L = sc.L
    xs = np.linspace(-L / 2, L / 2, int(200 * L) + 1)
    ys = np.linspace(-0.5, 0.5, 81)
    X, Y = np.meshgrid(xs, ys, indexing="ij")
    Z = sp.sample_mode(0, X.ravel(), Y.ravel()).reshape(X.shape)
    i, j = np.unravel_index(int(np.argmax(np.abs(Z))), Z.shape)
    x_p = xs[i]
    out["mode_peak_distance"] = float(L / 2 - abs(x_p))
    # parity under x → −x and y → −y (+1 even, −1 odd, 0 neither)
    norm = float(np.sum(Z**2))
    for name, Zr in (("mode_parity_x", Z[::-1, :]), ("mode_parity_y", Z[:, ::-1])):
        c = float(np.sum(Z * Zr) / norm)
        out[name] = 1.0 if c > 0.99 else (-1.0 if c < -0.99 else 0.0)
    # transverse wavelength at the peak (§V's definition, for a mode): the zero crossings y⁻ < y_p < y⁺ of
    # ζ(x_p, y) nearest to the peak bound one half-wave, so λ = 2 |y⁺ − y⁻|
    yy = np.linspace(-0.5, 0.5, 2001)
    zy = sp.sample_mode(0, np.full_like(yy, x_p), yy)
    sgn = np.sign(zy)
    idx = np.nonzero(sgn[:-1] * sgn[1:] < 0)[0]
    zeros = yy[idx] - zy[idx] * (yy[idx + 1] - yy[idx]) / (zy[idx + 1] - zy[idx])
    # a sample exactly at a node (e.g. y = 0 of a mode odd in y) is a zero too
    exact = np.nonzero((sgn == 0) & (np.abs(zy) < 1e-12))[0]
    exact = exact[(exact > 0) & (exact < yy.size - 1)]
    exact = exact[sgn[exact - 1] * sgn[exact + 1] < 0]
    zeros = np.sort(np.concatenate([zeros, yy[exact]]))
    y_p = float(yy[int(np.argmax(np.abs(zy)))])
    below, above = zeros[zeros < y_p], zeros[zeros > y_p]
    out["mode_zero_crossings"] = float(zeros.size)
    out["mode_peak_y"] = y_p
    out["mode_half_wavelength"] = float(above.min() - below.max()) if below.size and above.size else math.nan
    out["mode_wavelength"] = 2.0 * out["mode_half_wavelength"]
    # spectral estimate: dominant wavenumber of ζ(x_p, y) (zero-padded FFT)
    spec = np.abs(np.fft.rfft(zy - zy.mean(), n=16 * yy.size))
    k = np.fft.rfftfreq(16 * yy.size, d=yy[1] - yy[0])
    kmax = k[1 + int(np.argmax(spec[1:]))]
    out["mode_wavelength_spectral"] = float(1.0 / kmax) if kmax > 0 else math.nan
    # where the mode lives: fraction of ∫ζ² inside the compressed zones of the planar state
    if planar_profile is not None:
        s, syy = planar_profile["s"], planar_profile["sigma_yy_mid"]
        comp = -syy
        peak = comp.max()
        i_max = int(np.argmax(comp))
        beyond = np.nonzero(comp[i_max:] < COMPRESSED_ZONE_FRACTION * peak)[0]
        s_end = float(s[i_max + beyond[0]]) if beyond.size else float(s[-1])
        dist = L / 2 - np.abs(X)
        w = Z**2
        out["compressed_zone_end"] = s_end
        out["mode_in_compressed_fraction"] = float(w[dist <= s_end].sum() / w.sum())
        out["compressed_zone_area_fraction"] = float(min(1.0, 2 * s_end / L))
    prof = {"mode_x": xs, "mode_centerline": Z[:, j], "mode_y": yy, "mode_transverse": zy,
            "eigenvalues": vals}
    for k_, v in sp.certificate.items():
        if isinstance(v, (int, float, np.floating, np.integer, bool)):
            out[f"cert_{k_}"] = float(v)
    if sp.kinds:
        out["mode_is_corner"] = 1.0 if sp.kinds[0] == "corner" else 0.0
    return out, prof


def observe(sol: Solution, planar_profile: dict[str, np.ndarray] | None = None
            ) -> tuple[dict[str, float], dict[str, np.ndarray]]:
    """Dispatch on the scene's state."""
    state = sol.scene.state
    if state in ("planar", "tension_field"):
        return inplane_observables(sol)
    if state == "buckling":
        return buckling_observables(sol, planar_profile)
    raise NotImplementedError(f"no observables for state {state!r} yet")
