"""Observables of the wrinkled state (0 < ε ≪ ε_c), the paper's definitions (Part II, §III–V).

Measured from ``Solution``'s sampling functions, the same way for every solver:
  * λ — §V: |y⁺ − y⁻|, the zero crossings of ζ(0, y) nearest the centre.  NOTE: for a pattern even in
    y these bracket the crest at y = 0; for an odd one ζ(0, 0) = 0, so we take the crossings that
    bracket the crest nearest the centre — one rule for both parities (|y⁺ − y⁻| is half the period
    of cos(2πy/λ_period): the paper's λ, kept as defined);
  * A — §V.A, Fig. 7: the largest amplitude at the centre, ζ(0, 0) for an even pattern; in general |ζ|
    at the crest used for λ;
  * the transverse extent of |ζ(0, y)| > ``ENVELOPE_FRACTION`` of its maximum (Fig. 7B) and the
    wrinkled fraction of the length between the taut zones (|x| < L̃/2 − x*, Fig. 9);
  * Φ²(0) = (1/2W) ∫ (∂_y ζ)² dy at x = 0 (Eq. 9), measured from ζ;
  * σ_res — the residual transverse stress at the centre, ⟨σ_yy⟩_y(0), against B/λ² (Eq. 15);
  * U_plane − U, the energy gained over the planar state on the same mesh (Fig. 5A);
  * resolution: 2λ/h (rows per full period at the centre) against the solver's ``rows_needed``.
The in-plane observables (σ_yy profiles, x*, x_max, d, Δ̃, U) are those of ``inplane``.
"""

from __future__ import annotations

import math

import numpy as np

from repro.observables.inplane import _syy_avg, inplane_observables
from solvers.api import Solution

__all__ = ["wrinkled_observables", "wavelength_at_center", "N_YW", "ENVELOPE_FRACTION", "CREST_FRACTION"]

N_YW = 4001               # samples of ζ(0, y) across the width
ENVELOPE_FRACTION = 0.1   # |ζ| above this fraction of its maximum counts as wrinkled (Fig. 7B; Fig. 9)
CREST_FRACTION = 0.25     # crests below this fraction of max |ζ(0, ·)| are noise, not the pattern
N_XW, N_YG = 321, 81      # grid for the envelope along the length and for the ζ picture


def _zeros(y: np.ndarray, z: np.ndarray) -> np.ndarray:
    """Sign changes of sampled z(y), linearly interpolated; a sample exactly at a node whose neighbours
    have opposite signs (y = 0 of a pattern odd in y) is a zero too."""
    s = np.sign(z)
    idx = np.nonzero(s[:-1] * s[1:] < 0)[0]
    zeros = y[idx] - z[idx] * (y[idx + 1] - y[idx]) / (z[idx + 1] - z[idx])
    exact = np.nonzero(s[1:-1] == 0)[0] + 1
    exact = exact[s[exact - 1] * s[exact + 1] < 0]
    return np.sort(np.concatenate([zeros, y[exact]]))


def wavelength_at_center(y: np.ndarray, z: np.ndarray) -> dict[str, float]:
    """λ = |y⁺ − y⁻| around the crest nearest y = 0, A = |ζ| there, and the wrinkle count (§V).

    ``z`` is ζ(0, y) sampled on the increasing grid ``y``.  Returns NaN for λ and A when there is no
    pattern (max |ζ| = 0) or no zero on one side of the crest.
    """
    a = np.abs(z)
    top = float(a.max()) if a.size else 0.0
    out = {"wrinkle_wavelength": math.nan, "wrinkle_amplitude": math.nan, "wrinkle_count": 0.0,
           "wrinkle_crest_y": math.nan}
    if not top > 0:
        return out
    inner = (a[1:-1] >= a[:-2]) & (a[1:-1] >= a[2:]) & (a[1:-1] >= CREST_FRACTION * top)
    crests = np.nonzero(inner)[0] + 1
    if crests.size == 0:
        crests = np.array([int(np.argmax(a))])
    c = int(crests[np.argmin(np.abs(y[crests]))])
    zeros = _zeros(y, z)
    below, above = zeros[zeros < y[c]], zeros[zeros > y[c]]
    strong = np.nonzero(a >= ENVELOPE_FRACTION * top)[0]
    lo, hi = y[strong[0]], y[strong[-1]]
    out["wrinkle_count"] = float(np.sum((zeros > lo) & (zeros < hi)))
    out["wrinkle_crest_y"] = float(y[c])
    out["wrinkle_amplitude"] = float(a[c])
    if below.size and above.size:
        out["wrinkle_wavelength"] = float(above.min() - below.max())
    return out


def _spectral_half_period(y: np.ndarray, z: np.ndarray) -> float:
    """Half the dominant period of ζ(0, y) (Hann-windowed, zero-padded FFT): the spectral λ."""
    if not np.any(z):
        return math.nan
    w = np.hanning(z.size)
    n = 16 * z.size
    spec = np.abs(np.fft.rfft((z - z.mean()) * w, n=n))
    k = np.fft.rfftfreq(n, d=y[1] - y[0])
    kmax = k[1 + int(np.argmax(spec[1:]))]
    return 0.5 / kmax if kmax > 0 else math.nan


def wrinkled_observables(sol: Solution) -> tuple[dict[str, float], dict[str, np.ndarray]]:
    """Observables of a wrinkled solution: the in-plane ones plus λ, A, Φ², zones, σ_res, resolution."""
    out, prof = inplane_observables(sol)
    sc = sol.scene
    L = sc.L
    y = np.linspace(-0.5, 0.5, N_YW)
    z = sol.sample_displacement(np.zeros_like(y), y)[2]
    out.update(wavelength_at_center(y, z))
    lam, amp = out["wrinkle_wavelength"], out["wrinkle_amplitude"]
    out["wrinkle_wavelength_spectral"] = _spectral_half_period(y, z)
    out["amplitude_ratio"] = amp / lam if math.isfinite(lam) and lam > 0 else math.nan
    strong = y[np.abs(z) >= ENVELOPE_FRACTION * np.abs(z).max()] if np.any(z) else np.array([])
    out["wrinkle_half_width_fraction"] = float(strong.max() - strong.min()) if strong.size else math.nan
    # Eq. 9: Φ²(0) = (1/2W) ∫ (∂_y ζ)² dy, W = 1
    dz = np.gradient(z, y)
    out["phi2_center"] = float(0.5 * np.trapezoid(dz * dz, y))
    # the envelope along the length: a(x) = max_y |ζ(x, y)|
    xs = np.linspace(-L / 2, L / 2, N_XW)
    ys = np.linspace(-0.5, 0.5, N_YG)
    X, Y = np.meshgrid(xs, ys, indexing="ij")
    Z = sol.sample_displacement(X.ravel(), Y.ravel())[2].reshape(X.shape)
    env = np.abs(Z).max(axis=1)
    x_star = out.get("x_star_mid", math.nan)
    between = np.abs(xs) < L / 2 - x_star if math.isfinite(x_star) else np.ones_like(xs, dtype=bool)
    if env.max() > 0 and between.any():
        out["wrinkle_length_fraction"] = float(np.mean(env[between] >= ENVELOPE_FRACTION * env.max()))
    else:
        out["wrinkle_length_fraction"] = math.nan
    # Eq. 15: the residual transverse compression at the centre against B/λ²
    sigma_res = float(_syy_avg(sol, np.array([L / 2]))[0]) * sc.T
    out["residual_stress_center_over_T"] = sigma_res / sc.T
    B = sc.bending_modulus
    out["residual_stress_times_lambda2_over_B"] = (-sigma_res * lam**2 / B if math.isfinite(lam) and B > 0
                                                   else math.nan)
    if sol.reference_planar_energy is not None:
        out["energy_gain"] = float(sol.reference_planar_energy) - out["U"]
    # resolution honesty: rows per wavelength at the centre against what the solver needs
    h, need = sol.h_across, sol.rows_needed
    # NOTE: per full period 2|y⁺ − y⁻| (the paper's λ is the half period), as ``Solution.rows_needed``
    out["rows_per_wavelength"] = 2.0 * lam / h if (h and math.isfinite(lam)) else math.nan
    out["rows_needed"] = float(need) if need is not None else math.nan
    out["under_resolved"] = float(not (out["rows_per_wavelength"] >= out["rows_needed"]))
    cert = sol.certificate
    if cert is not None:
        out.update(cert_certified=float(cert.certified), cert_n_negative=float(cert.n_negative),
                   cert_gradient_norm=float(cert.gradient_norm),
                   cert_lowest_eigenvalue=float(cert.lowest_eigenvalue))
    out["n_branches"] = float(len(sol.branches))
    step = max(1, N_YW // 400)
    prof.update(zeta_center_y=y[::step], zeta_center=z[::step], envelope_x=xs, envelope=env,
                zeta_grid=Z.astype(np.float32), zeta_grid_extent=np.array([-L / 2, L / 2, -0.5, 0.5]))
    if sol.branches:
        prof.update(branch_energy=np.array([b.energy for b in sol.branches]),
                    branch_wavelength=np.array([b.wavelength for b in sol.branches]),
                    branch_n_wrinkles=np.array([b.n_wrinkles for b in sol.branches], dtype=float),
                    branch_certified=np.array([b.certified for b in sol.branches], dtype=float),
                    branch_label=np.array([b.label for b in sol.branches]))
    return out, prof
