"""Observables of the buckling spectrum (Part I; §I, §II.A, Fig. 9): ε_c, the gap to the next mode, the
mode's transverse wavelength at its peak, the distance of its peak from the clamp, its parity, and the
fraction of ∫ζ² inside the compressed zones of the planar prestress.
"""

from __future__ import annotations

import math

import numpy as np

from repro.observables.inplane import N_S, syy_mid
from solvers.api import Solution

__all__ = ["buckling_observables", "COMPRESSED_ZONE_FRACTION"]

COMPRESSED_ZONE_FRACTION = 0.1  # the compressed zone ends where −σ_yy(s,0) falls below 10 % of its peak


def buckling_observables(sol: Solution) -> tuple[dict[str, float], dict[str, np.ndarray]]:
    """Observables of the buckling spectrum (Part I; §I, §II.A, Fig. 9).

    The compressed zones are those of the planar prestress the spectrum was computed on, which the
    buckling solution carries (``sample_stress``); without it the zone observables are left out.
    """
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
    if sol.sample_stress is not None:
        s = np.linspace(0.0, L / 2, N_S)
        comp = -syy_mid(sol, s)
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
