"""Relaxed (Pipkin) membrane density: properties and finite-difference checks (``solvers.fem.relaxed``).

Known facts tested: the relaxed density is the convex, isotropic, degree-2 homogeneous envelope below
plane-stress Hooke (Pipkin 1986); its stress is continuous across the taut/wrinkled/slack boundaries
(C¹); energy, stress and tangent agree with finite differences inside each regime.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from solvers.fem import relaxed

NUS = st.floats(0.0, 0.49)
PRINCIPAL = st.floats(-1.0, 1.0)
ANGLE = st.floats(0.0, np.pi)


def strain_from_principal(e1: float, e2: float, theta: float) -> np.ndarray:
    """Engineering strain (ε_xx, ε_yy, γ_xy) with principal values e1, e2, e1 along (cos θ, sin θ)."""
    c, s = np.cos(theta), np.sin(theta)
    exx = e1 * c * c + e2 * s * s
    eyy = e1 * s * s + e2 * c * c
    exy = (e1 - e2) * c * s
    return np.array([exx, eyy, 2.0 * exy])


def regime_strain(regime: int, nu: float, r1: float, r2: float, theta: float) -> np.ndarray:
    """A strain well inside ``regime`` (margins ≥ 0.05 in the defining inequalities), r1, r2 ∈ [0, 1]."""
    if regime == relaxed.TAUT:
        e1 = 0.1 + r1
        e2 = -nu * e1 + 0.05 + r2 * (1.05 * e1 - (-nu * e1 + 0.05))  # −ν e1 + 0.05 ≤ e2 ≤ ~e1
        e2 = min(e2, e1 - 0.05)
    elif regime == relaxed.WRINKLED:
        e1 = 0.1 + r1
        e2 = -nu * e1 - 0.05 - r2
    else:
        e1 = -0.05 - r1
        e2 = e1 - 0.05 - r2
    return strain_from_principal(e1, e2, theta)


@given(nu=NUS, a=PRINCIPAL, b=PRINCIPAL, th=ANGLE)
def test_relaxed_never_exceeds_hooke(nu: float, a: float, b: float, th: float) -> None:
    g = strain_from_principal(max(a, b), min(a, b), th)
    assert relaxed.energy(g, nu) <= relaxed.hooke_energy(g, nu) + 1e-15


@given(nu=NUS, a=PRINCIPAL, b=PRINCIPAL, th=ANGLE, phi=ANGLE)
def test_rotation_invariance(nu: float, a: float, b: float, th: float, phi: float) -> None:
    """w(RεRᵀ) = w(ε) and σ(RεRᵀ) = R σ(ε) Rᵀ."""
    e1, e2 = max(a, b), min(a, b)
    g0 = strain_from_principal(e1, e2, th)
    g1 = strain_from_principal(e1, e2, th + phi)
    assert relaxed.energy(g1, nu) == pytest.approx(relaxed.energy(g0, nu), rel=1e-12, abs=1e-15)
    s0 = relaxed.stress(g0, nu)
    S0 = np.array([[s0[0], s0[2]], [s0[2], s0[1]]])
    R = np.array([[np.cos(phi), -np.sin(phi)], [np.sin(phi), np.cos(phi)]])
    S1 = R @ S0 @ R.T
    s1 = relaxed.stress(g1, nu)
    np.testing.assert_allclose(s1, [S1[0, 0], S1[1, 1], S1[0, 1]], atol=1e-12)


@given(nu=NUS, a=PRINCIPAL, b=PRINCIPAL, th=ANGLE, lam=st.floats(0.0, 10.0))
def test_positive_homogeneity(nu: float, a: float, b: float, th: float, lam: float) -> None:
    g = strain_from_principal(max(a, b), min(a, b), th)
    assert relaxed.energy(lam * g, nu) == pytest.approx(lam**2 * relaxed.energy(g, nu), rel=1e-11, abs=1e-15)
    np.testing.assert_allclose(relaxed.stress(lam * g, nu), lam * relaxed.stress(g, nu), atol=1e-12)


@given(nu=NUS, p=st.lists(st.floats(-1.0, 1.0), min_size=6, max_size=6), t=st.floats(0.0, 1.0))
def test_convexity_along_segments(nu: float, p: list[float], t: float) -> None:
    ga, gb = np.array(p[:3]), np.array(p[3:])
    lhs = relaxed.energy(t * ga + (1 - t) * gb, nu)
    assert lhs <= t * relaxed.energy(ga, nu) + (1 - t) * relaxed.energy(gb, nu) + 1e-13


@pytest.mark.parametrize(
    "regime", [relaxed.TAUT, relaxed.WRINKLED, relaxed.SLACK], ids=["taut", "wrinkled", "slack"]
)
@settings(max_examples=40)
@given(nu=NUS, r1=st.floats(0.0, 1.0), r2=st.floats(0.0, 1.0), th=ANGLE)
def test_finite_differences(regime: int, nu: float, r1: float, r2: float, th: float) -> None:
    """σ = ∂w/∂γ and D = ∂σ/∂γ by central differences, inside each regime (h = 1e-6)."""
    g = regime_strain(regime, nu, r1, r2, th)
    assert relaxed.classify(g, nu) == regime
    h = 1e-6
    sig = relaxed.stress(g, nu)
    D = relaxed.tangent(g, nu)
    for k in range(3):
        dg = np.zeros(3)
        dg[k] = h
        dw = (relaxed.energy(g + dg, nu) - relaxed.energy(g - dg, nu)) / (2 * h)
        assert dw == pytest.approx(sig[k], abs=1e-8)
        ds = (relaxed.stress(g + dg, nu) - relaxed.stress(g - dg, nu)) / (2 * h)
        np.testing.assert_allclose(ds, D[:, k], atol=1e-6)
    np.testing.assert_allclose(D, D.T, atol=1e-14)
    assert np.linalg.eigvalsh(D).min() >= -1e-12


@given(nu=NUS, e1=st.floats(0.01, 1.0), th=ANGLE, d=st.floats(-1e-7, 1e-7))
def test_stress_continuous_across_taut_wrinkled_boundary(nu: float, e1: float, th: float, d: float) -> None:
    """C¹: at e₂ = −ν e₁ (± d) Hooke and uniaxial tension agree: σ = Y e₁ n₁⊗n₁ + O(d)."""
    g = strain_from_principal(e1, -nu * e1 + d, th)
    c, s = np.cos(th), np.sin(th)
    np.testing.assert_allclose(relaxed.stress(g, nu), e1 * np.array([c * c, s * s, c * s]), atol=2e-7)
    assert relaxed.energy(g, nu) == pytest.approx(0.5 * e1 * e1, abs=1e-7 * e1)


@given(nu=NUS, e2=st.floats(-1.0, 0.0), th=ANGLE, d=st.floats(-1e-7, 1e-7))
def test_stress_continuous_at_slack_boundary(nu: float, e2: float, th: float, d: float) -> None:
    g = strain_from_principal(d, e2 + min(d, 0.0), th)
    np.testing.assert_allclose(relaxed.stress(g, nu), 0.0, atol=2e-7)


@given(nu=NUS, r1=st.floats(0.0, 1.0), r2=st.floats(0.0, 1.0), th=ANGLE)
def test_wrinkled_elastic_strain_and_uniaxial_stress(nu: float, r1: float, r2: float, th: float) -> None:
    """Wrinkled: σ = Y e₁ n₁⊗n₁, ε_el = e₁(n₁⊗n₁ − ν n₂⊗n₂), and ε − ε_el is negative semi-definite."""
    g = regime_strain(relaxed.WRINKLED, nu, r1, r2, th)
    e1, e2, c, s = relaxed.principal_strains(g)
    np.testing.assert_allclose(relaxed.stress(g, nu), e1 * np.array([c * c, s * s, c * s]), atol=1e-13)
    el = relaxed.elastic_strain(g, nu)
    np.testing.assert_allclose(el, strain_from_principal(e1, -nu * e1, th), atol=1e-12)
    w = g - el
    Wm = np.array([[w[0], w[2] / 2], [w[2] / 2, w[1]]])
    assert np.linalg.eigvalsh(Wm).max() <= 1e-12


def test_blended_tangent_is_convex_combination_on_boundary() -> None:
    """On e₂ = −ν e₁ the blended tangent is the mean of the two one-sided Hessians."""
    nu = 0.4
    g = strain_from_principal(0.01, -nu * 0.01, 0.3)
    Dh = relaxed.hooke_tangent(g, nu)
    Dw = relaxed.tangent(strain_from_principal(0.01, -nu * 0.01 - 1e-15, 0.3), nu)
    np.testing.assert_allclose(relaxed.tangent(g, nu, blend=0.1), 0.5 * (Dh + Dw), atol=1e-9)


# ------------------------------------------------------------------ smoothed density (continuation)
STRAIN = st.floats(-1e-2, 1e-2)


@settings(max_examples=60)
@given(nu=NUS, g=st.lists(STRAIN, min_size=3, max_size=3), lh=st.floats(-4.0, -2.0))
def test_smoothed_finite_differences(nu: float, g: list[float], lh: float) -> None:
    """σ_h = ∂w_h/∂γ and D_h = ∂σ_h/∂γ by central differences at any strain (w_h is C^∞ off e₁ = e₂)."""
    gam = np.array(g)
    h = 10.0**lh
    step = 1e-4 * h
    sig = relaxed.smoothed_stress(gam, nu, h)
    D = relaxed.smoothed_tangent(gam, nu, h)
    for k in range(3):
        dg = np.zeros(3)
        dg[k] = step
        dw = (relaxed.smoothed_energy(gam + dg, nu, h)
              - relaxed.smoothed_energy(gam - dg, nu, h)) / (2 * step)
        assert dw == pytest.approx(sig[k], abs=1e-7 * h)
        ds = (relaxed.smoothed_stress(gam + dg, nu, h)
              - relaxed.smoothed_stress(gam - dg, nu, h)) / (2 * step)
        np.testing.assert_allclose(ds, D[:, k], atol=1e-5)
    np.testing.assert_allclose(D, D.T, atol=1e-14)
    assert np.linalg.eigvalsh(D).min() >= -1e-12


@given(nu=NUS, a=PRINCIPAL, b=PRINCIPAL, th=ANGLE, lh=st.floats(-8.0, -1.0))
def test_smoothed_converges_to_relaxed(nu: float, a: float, b: float, th: float, lh: float) -> None:
    """w ≤ w_h ≤ w + h²/(1−ν²) and |σ_h − σ| ≤ h/(1−ν): uniform convergence, O(h²) and O(h)."""
    g = 1e-2 * strain_from_principal(max(a, b), min(a, b), th)
    h = 10.0**lh
    w, wh = relaxed.energy(g, nu), relaxed.smoothed_energy(g, nu, h)
    assert w - 1e-18 <= wh <= w + h * h / (1.0 - nu * nu) + 1e-18
    assert np.abs(relaxed.smoothed_stress(g, nu, h) - relaxed.stress(g, nu)).max() <= h / (1.0 - nu) + 1e-15


@given(nu=NUS, p=st.lists(STRAIN, min_size=6, max_size=6), t=st.floats(0.0, 1.0), lh=st.floats(-6.0, -2.0))
def test_smoothed_convex_and_monotone_in_width(nu: float, p: list[float], t: float, lh: float) -> None:
    """w_h is convex, and decreases with h (so U_h ↓ U along the continuation)."""
    h = 10.0**lh
    ga, gb = np.array(p[:3]), np.array(p[3:])
    lhs = relaxed.smoothed_energy(t * ga + (1 - t) * gb, nu, h)
    rhs = t * relaxed.smoothed_energy(ga, nu, h) + (1 - t) * relaxed.smoothed_energy(gb, nu, h)
    assert lhs <= rhs + 1e-16
    assert relaxed.smoothed_energy(ga, nu, 0.5 * h) <= relaxed.smoothed_energy(ga, nu, h) + 1e-20


@given(nu=NUS, m=st.floats(-1e-2, 1e-2), th=ANGLE, d=st.floats(1e-12, 1e-9))
def test_smoothed_stress_continuous_at_isotropic_strain(nu: float, m: float, th: float, d: float) -> None:
    """C¹ at e₁ = e₂ (the (1+ν) scaling of the first term): σ_h(m·I + d·dev) → σ_h(m·I) as d → 0.

    With the same width in both terms the stress would jump by O(h) with the direction of the tiny
    deviator (a kink); here the jump is bounded by the tangent, O(d).
    """
    h = 1e-3
    iso = np.array([m, m, 0.0])
    g = iso + strain_from_principal(d, -d, th)
    np.testing.assert_allclose(relaxed.smoothed_stress(g, nu, h), relaxed.smoothed_stress(iso, nu, h),
                               atol=10.0 * d)
