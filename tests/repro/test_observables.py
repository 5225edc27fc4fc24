"""Known answers for the observables (repro.observables) on analytic Solutions, and the registry's
completeness: several refutations rest on these definitions, so each is checked on its own here."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from repro.observables import OBSERVABLES, buckling_observables, inplane_observables, wrinkled_observables
from repro.observables.registry import names_for
from repro.states import observe
from solvers.api import MinimumCertificate, Resolution, Scene, SolveMeta, Solution, Spectrum

T, NU, L = 0.01, 0.4, 8.0


def _meta() -> SolveMeta:
    return SolveMeta("analytic", converged=True, iterations=0, residual=0.0, n_dofs=0, wall_time=0.0)


def _solution(state: str, syy=None, zeta=None, uy=None, eps: float = 0.0, **kw) -> Solution:
    """σ_xx = T, σ_yy = syy(s)·T (s = L̃/2 − |x|), u_y = uy(y) (default −νT̃y), ζ = zeta(x, y)."""
    scene = Scene(state=state, L=L, nu=NU, T=T, eps=eps)

    def stress(x, y):
        x = np.asarray(x, float)
        s = L / 2 - np.abs(x)
        sy = syy(s) * T if syy is not None else np.zeros_like(s)
        return np.vstack([np.full_like(s, T), sy, np.zeros_like(s)])

    def disp(x, y):
        x, y = np.asarray(x, float), np.asarray(y, float)
        z = zeta(x, y) if zeta is not None else np.zeros_like(x)
        u_y = uy(y) if uy is not None else -NU * T * y
        return np.vstack([T * x, u_y, z])

    return Solution(scene=scene, resolution=Resolution("ci", 0), meta=_meta(), sample_stress=stress,
                    sample_displacement=disp, energy=-1.0, realized_tension=T, **kw)


def _sign_change_profile(s0: float, depth: float, gap: float = 0.6):
    """σ_yy/T(s) = −depth·cos(π(s − s_m)/(2·gap))·exp(−((s − s_m)/(2·gap))²), s_m = s0 + gap: tensile
    near the clamp, a sign change at s0 and a compressive minimum −depth at s_m, symmetric about it."""
    s_m = s0 + gap

    def f(s):
        t = (np.asarray(s, float) - s_m) / (2 * gap)
        return -depth * np.cos(np.pi * t) * np.exp(-t * t)
    return f


_bump_profile = _sign_change_profile


@settings(max_examples=15, deadline=None)
@given(s0=st.floats(0.2, 1.0), gap=st.floats(0.4, 1.2), depth=st.floats(1e-3, 1e-2))
def test_sign_change_and_minimum_of_sigma_yy(s0, gap, depth):
    """x* is the sign change of σ_yy(s, 0); x_max and the peak are the vertex of the compressive bump."""
    out, _ = inplane_observables(_solution("planar", syy=_sign_change_profile(s0, depth, gap)))
    assert out["x_star_mid"] == pytest.approx(s0, abs=1e-9)
    # the least-squares quadratic over ±0.1 W (observables.PEAK_WINDOW) of a bump symmetric about its
    # minimum has no bias in the location; in the value, its quartic term: ≪ 1e-3 of the peak
    # quadratic over ±0.1 W: its quartic term and sample-centred window
    assert out["x_max_mid"] == pytest.approx(s0 + gap, abs=1e-4)
    assert out["peak_compression_mid"] == pytest.approx(depth, rel=1e-3)
    assert out["d_mid"] == pytest.approx(gap, abs=1e-4)
    # σ_yy independent of y: the width average equals the midline
    assert out["peak_compression_avg"] == pytest.approx(out["peak_compression_mid"], rel=1e-9)


def test_uniform_strip_contracts_by_poisson():
    """u_y = −νT̃y: Δ̃ = u_y(−½) − u_y(½) = νT̃ everywhere."""
    out, prof = inplane_observables(_solution("planar"))
    assert out["delta_center"] == pytest.approx(NU * T, rel=1e-12)
    assert out["delta_center_over_nuT"] == pytest.approx(1.0, rel=1e-12)
    assert out["phi2_slaving_center"] == pytest.approx(0.0, abs=1e-15)
    np.testing.assert_allclose(prof["delta"], NU * T, rtol=1e-12)


def _mode_spectrum(lam: float) -> Spectrum:
    def mode(k, x, y):
        x, y = np.asarray(x, float), np.asarray(y, float)
        s = L / 2 - np.abs(x)
        return np.exp(-((s - 1.0) / 0.4) ** 2 - (y / 0.3) ** 2) * np.cos(2 * np.pi * y / lam)
    return Spectrum(values=np.array([1e-6, 0.9e-6]), sample_mode=mode)


@pytest.mark.parametrize("lam", [0.15, 0.2, 0.3])
def test_mode_wavelength_of_a_cosine_mode(lam):
    """ζ = bump(x)·exp(−(y/0.3)²)·cos(2πy/λ): the mode wavelength 2|y⁺ − y⁻| around the peak is λ,
    spectrally too."""
    sol = _solution("buckling", spectrum=_mode_spectrum(lam))
    out, _ = buckling_observables(sol)
    assert out["mode_wavelength"] == pytest.approx(lam, rel=2e-3)
    assert out["mode_half_wavelength"] == pytest.approx(lam / 2, rel=2e-3)
    assert out["mode_peak_distance"] == pytest.approx(1.0, abs=5e-3)
    assert out["eps_c"] == 1e-6 and out["mode_gap"] == pytest.approx(0.1)


def _wrinkles(A: float, lam: float, odd: bool = False):
    """ζ = A·b(x)·cos(2πy/λ) (sin if ``odd``), b = 1 in the middle, 0 at the clamps."""
    def z(x, y):
        x, y = np.asarray(x, float), np.asarray(y, float)
        s = L / 2 - np.abs(x)
        b = np.clip(s / 1.0, 0.0, 1.0) ** 2
        trig = np.sin if odd else np.cos
        return A * b * trig(2 * np.pi * y / lam)
    return z


@pytest.mark.parametrize("n", [4, 7, 12])
def test_wrinkle_wavelength_amplitude_and_confinement(n):
    """ζ = A cos(2πy/λ) with n whole periods across W: the paper's λ = |y⁺ − y⁻| = λ/2, A = ζ(0, 0),
    Φ²(0) = (1/2)∫(∂_yζ)² dy = A²π²/λ² (Eq. 9), 2n zero crossings across the width."""
    lam, A = 1.0 / n, 2e-3
    eps = 1e-8
    sol = _solution("wrinkled", zeta=_wrinkles(A, lam), eps=eps, h_across=lam / 20, rows_needed=6.0,
                    certificate=MinimumCertificate(1e-12, 0, "full", True))
    out, prof = wrinkled_observables(sol)
    assert out["wrinkle_wavelength"] == pytest.approx(lam / 2, rel=1e-3)
    assert out["wrinkle_wavelength_spectral"] == pytest.approx(lam / 2, rel=2e-2)
    assert out["wrinkle_amplitude"] == pytest.approx(A, rel=1e-6)
    assert out["amplitude_ratio"] == pytest.approx(A / (lam / 2), rel=1e-3)
    # np.gradient on the 4001 samples of ζ(0, y): O((2π h/λ)²) ≈ 1e-4 at n = 12
    assert out["phi2_center"] == pytest.approx(A**2 * np.pi**2 / lam**2, rel=5e-4)
    assert out["wrinkle_count"] == 2 * n
    assert out["rows_per_wavelength"] == pytest.approx(20.0, rel=1e-3)  # per full period λ_period/h
    assert out["under_resolved"] == 0.0 and out["cert_certified"] == 1.0
    # the whole width is wrinkled; and the whole length between the (absent) taut zones but the clamp ramp
    assert out["wrinkle_half_width_fraction"] == pytest.approx(1.0, abs=0.02)


def test_odd_pattern_uses_the_crest_nearest_the_centre():
    """ζ(0, 0) = 0 by parity: λ and A come from the crest nearest the centre."""
    lam, A = 0.2, 1e-3
    out, _ = wrinkled_observables(_solution("wrinkled", zeta=_wrinkles(A, lam, odd=True), eps=1e-8))
    assert abs(out["wrinkle_crest_y"]) == pytest.approx(lam / 4, abs=1e-3)
    assert out["wrinkle_wavelength"] == pytest.approx(lam / 2, rel=1e-3)
    assert out["wrinkle_amplitude"] == pytest.approx(A, rel=1e-4)


def test_under_resolved_and_no_pattern():
    lam = 0.1
    sol = _solution("wrinkled", zeta=_wrinkles(1e-3, lam), eps=1e-8, h_across=lam / 4, rows_needed=6.0)
    out, _ = wrinkled_observables(sol)
    assert out["rows_per_wavelength"] == pytest.approx(4.0, rel=1e-3) and out["under_resolved"] == 1.0
    flat, _ = wrinkled_observables(_solution("wrinkled", eps=1e-3))
    assert math.isnan(flat["wrinkle_wavelength"]) and math.isnan(flat["amplitude_ratio"])


def test_central_half_width_envelope():
    """Wrinkles under a Gaussian envelope of half-width w: |ζ| > 10 % of max over |y| < w·√(ln 10)."""
    lam, w = 0.05, 0.2

    def z(x, y):
        y = np.asarray(y, float)
        return 1e-3 * np.exp(-(y / w) ** 2) * np.cos(2 * np.pi * y / lam) * np.ones_like(np.asarray(x, float))
    out, _ = wrinkled_observables(_solution("wrinkled", zeta=z, eps=1e-8))
    assert out["wrinkle_half_width_fraction"] == pytest.approx(2 * w * math.sqrt(math.log(10)), abs=2 * lam)


def test_tension_field_confinement_and_energy_gain():
    """The TFT state's Φ²(0) is the solver's measured confinement; the gain is U_plane − U."""
    sol = _solution("tension_field", confinement=lambda x: 0.003 + 0 * np.asarray(x, float),
                    reference_planar_energy=-0.9)
    out, _ = inplane_observables(sol)
    assert out["phi2_center"] == out["phi2_direct_center"] == pytest.approx(0.003)
    assert out["phi_center"] == pytest.approx(math.sqrt(0.003))
    assert out["energy_gain"] == pytest.approx(0.1)
    assert out["energy_gain_fraction"] == pytest.approx(0.1 / 0.9)


def test_diagnostics_never_replace_an_observable():
    sol = _solution("planar", diagnostics={"delta_center": 123.0, "x_star_mid": -1.0})
    out, _ = inplane_observables(sol)
    assert out["delta_center"] == pytest.approx(NU * T)
    assert out["solver_delta_center"] == 123.0 and out["solver_x_star_mid"] == -1.0


@pytest.mark.parametrize("state", ["planar", "tension_field", "buckling", "wrinkled"])
def test_every_registered_observable_is_computed(state):
    """The registry's names for a state ⊆ what that state's function computes (no phantom names)."""
    kw = dict(spectrum=_mode_spectrum(0.15)) if state == "buckling" else {}
    if state == "tension_field":
        kw.update(confinement=lambda x: 0.003 + 0 * np.asarray(x, float), reference_planar_energy=-0.9)
    if state == "wrinkled":
        kw.update(zeta=_wrinkles(1e-3, 0.1), h_across=0.01, rows_needed=6.0, reference_planar_energy=-0.9)
    sol = _solution(state, syy=_bump_profile(0.5, 1.2, 5e-3), eps=1e-8 if state == "wrinkled" else 0.0, **kw)
    out, _ = observe(sol)  # a buckling solution carries its planar prestress (``sample_stress``)
    missing = names_for(state) - set(out)
    assert not missing, f"registered for {state} but not computed: {sorted(missing)}"
    assert len({o.name for o in OBSERVABLES}) == len(OBSERVABLES)
