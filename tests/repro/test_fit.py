"""Fits: exact recovery on exact power laws, coverage on noisy ones, refusal on too little data."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from repro.fit import FitRefused, fit_constant, fit_power_law, richardson


@given(p=st.floats(-3, 3), c=st.floats(1e-3, 1e3), x0=st.floats(1e-6, 1e3),
       decades=st.floats(0.51, 6), n=st.integers(3, 12))
def test_power_law_exact_recovery(p, c, x0, decades, n):
    x = x0 * np.logspace(0, decades, n)
    f = fit_power_law(x, c * x**p)
    assert f.value == pytest.approx(p, abs=1e-9)
    assert f.prefactor == pytest.approx(c, rel=1e-7)
    assert f.stderr < 1e-8


def test_power_law_interval_coverage():
    """Over many noisy samples the ±2σ interval contains the true exponent ≈ 95 % of the time."""
    rng = np.random.default_rng(1)
    x = np.logspace(0, 2, 8)
    hits = 0
    trials = 2000
    for _ in range(trials):
        y = 3.0 * x**0.25 * np.exp(rng.normal(0, 0.05, x.size))
        f = fit_power_law(x, y)
        hits += abs(f.value - 0.25) <= 2 * f.stderr
    # t-distribution with 6 dof: P(|t| ≤ 2) ≈ 0.908; a wrong stderr (e.g. ×0.5 or ×2) misses this band
    assert 0.87 <= hits / trials <= 0.95


@pytest.mark.parametrize("x,y,why", [
    ([1, 10], [1, 2], "at least 3"),
    ([1, 1.5, 2], [1, 2, 3], "decades"),
    ([1, 10, 100], [1, -2, 3], "y > 0"),
    ([1, 10, math.nan], [1, 2, 3], "non-finite"),
])
def test_power_law_refuses(x, y, why):
    with pytest.raises(FitRefused, match=why):
        fit_power_law(np.array(x, float), np.array(y, float))


@given(c=st.floats(-1e3, 1e3).filter(lambda v: abs(v) > 1e-6), n=st.integers(3, 10))
def test_constant_exact(c, n):
    f = fit_constant(np.full(n, c))
    assert f.value == pytest.approx(c)
    assert f.stderr == pytest.approx(0, abs=1e-9 * abs(c))
    assert f.prefactor == pytest.approx(0, abs=1e-12)


def test_constant_refuses_two_points():
    with pytest.raises(FitRefused):
        fit_constant(np.array([1.0, 2.0]))


@settings(max_examples=50)
@given(f0=st.floats(-10, 10), a=st.floats(0.1, 10), p=st.floats(0.7, 3.5))
def test_richardson_recovers_order_and_limit(f0, a, p):
    h = np.array([4.0, 2.0, 1.0]) * 0.01
    vals = list(f0 + a * h**p)
    err, order, extrap = richardson(vals)
    assert order == pytest.approx(p, rel=1e-6)
    assert extrap == pytest.approx(f0, abs=1e-9 + 1e-6 * abs(a))
    true_err = abs(vals[-1] - f0)
    assert true_err <= err <= 1.3 * true_err  # GCI with safety factor 1.25


def test_richardson_oscillating_is_conservative():
    err, order, _ = richardson([1.0, 1.1, 1.05])
    assert math.isnan(order) and err == pytest.approx(1.25 * 0.05)
