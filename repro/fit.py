"""Fits used by the claims: power law and constant, each with its regression uncertainty.

A power law y = c·x^p is fitted by ordinary least squares on (ln x, ln y); the standard error of p is
the OLS one, s_p = sqrt(SSR/(n−2) / Σ(ln x − mean)²).  A constant is the mean with s = std/√n.
Both refuse (``FitRefused``) on fewer than 3 points; the power law also on less than half a decade of
range in x, on non-positive data and on non-finite data — a fit that cannot tell is never reported.

The discretization error of a fitted value is not a regression error: it comes from repeating the fit
on a coarser mesh (``richardson``), and the runner combines both.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

import numpy as np

__all__ = ["FitRefused", "FitResult", "fit_power_law", "fit_constant", "richardson", "MIN_POINTS",
           "MIN_DECADES", "FITS", "COMBINES", "claim_number"]

MIN_POINTS = 3
MIN_DECADES = 0.5


class FitRefused(ValueError):
    """The data cannot support the fit (too few points, too narrow a range, invalid values)."""


@dataclass(frozen=True)
class FitResult:
    """A fitted value with its standard error.

    For ``kind == "power_law"``: ``value`` is the exponent p, ``prefactor`` is c in y = c x^p.
    For ``kind == "constant"``: ``value`` is the mean, ``prefactor`` the relative spread (max−min)/|mean|.
    """

    kind: str
    value: float
    stderr: float
    n: int
    prefactor: float
    residual: float


def _clean(x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    x = np.asarray(x, dtype=float).ravel()
    y = np.asarray(y, dtype=float).ravel()
    if x.shape != y.shape:
        raise FitRefused(f"x and y differ in length ({x.size} vs {y.size})")
    if x.size < MIN_POINTS:
        raise FitRefused(f"need at least {MIN_POINTS} points, got {x.size}")
    if not (np.all(np.isfinite(x)) and np.all(np.isfinite(y))):
        raise FitRefused("non-finite data point")
    return x, y


def fit_power_law(x: np.ndarray, y: np.ndarray) -> FitResult:
    """Fit y = c·x^p by least squares in log–log; returns p ± s_p."""
    x, y = _clean(x, y)
    if np.any(x <= 0) or np.any(y <= 0):
        raise FitRefused("power-law fit needs x > 0 and y > 0")
    lx, ly = np.log(x), np.log(y)
    decades = (lx.max() - lx.min()) / math.log(10.0)
    if decades < MIN_DECADES:
        raise FitRefused(f"x spans {decades:.2f} decades, need at least {MIN_DECADES}")
    A = np.vstack([lx, np.ones_like(lx)]).T
    (p, lnc), *_ = np.linalg.lstsq(A, ly, rcond=None)
    res = ly - (p * lx + lnc)
    ssr = float(res @ res)
    n = x.size
    sxx = float(((lx - lx.mean()) ** 2).sum())
    stderr = math.sqrt(ssr / (n - 2) / sxx) if n > 2 else math.inf
    return FitResult("power_law", float(p), stderr, n, float(math.exp(lnc)), math.sqrt(ssr / n))


def fit_constant(y: np.ndarray, x: np.ndarray | None = None) -> FitResult:
    """Fit y = const: the mean ± std/√n; ``prefactor`` is the relative spread (max−min)/|mean|."""
    y = np.asarray(y, dtype=float).ravel()
    x = np.arange(y.size, dtype=float) if x is None else x
    _, y = _clean(x, y)
    mean = float(y.mean())
    std = float(y.std(ddof=1))
    spread = float((y.max() - y.min()) / abs(mean)) if mean != 0 else math.inf
    return FitResult("constant", mean, std / math.sqrt(y.size), y.size, spread, std)


def richardson(values_coarse_to_fine: list[float], ratio: float = 2.0,
               safety: float = 1.25) -> tuple[float, float, float]:
    """Discretization error of the finest value from a refinement ladder (mesh size ÷ ``ratio``).

    Returns (error estimate, observed order p, extrapolated value).  With three or more levels the
    observed order is p = ln(|f₂−f₁|/|f₃−f₂|)/ln r and the error is the grid convergence index
    GCI = safety·|f₃−f₂|/(r^p − 1) (Roache), p clipped to [0.5, 4].  Where p cannot be measured
    (oscillating or two levels only) the error is safety·|f_fine − f_prev| (no order assumed) and p is NaN.
    """
    f = [float(v) for v in values_coarse_to_fine]
    if len(f) < 2 or not all(math.isfinite(v) for v in f):
        return math.inf, math.nan, f[-1] if f else math.nan
    d_fine = f[-1] - f[-2]
    if len(f) >= 3:
        d_prev = f[-2] - f[-3]
        if d_fine == 0.0:
            return 0.0, math.nan, f[-1]
        if d_prev != 0.0 and np.sign(d_prev) == np.sign(d_fine) and abs(d_prev) > abs(d_fine):
            p = math.log(abs(d_prev) / abs(d_fine)) / math.log(ratio)
            p_used = min(max(p, 0.5), 4.0)
            err = safety * abs(d_fine) / (ratio**p_used - 1.0)
            return err, p, f[-1] + d_fine / (ratio**p_used - 1.0)
    return safety * abs(d_fine), math.nan, f[-1]


def ladder_error(values_coarse_to_fine: list[float], coarse_unresolved: bool) -> tuple[float, float, float]:
    """``richardson`` of a wrinkled ladder: a coarse level that does not resolve λ is outside the
    asymptotic range, so no order is measured from it — then only the finest two levels count, giving
    the no-order estimate safety·|f_fine − f_prev| (the claims, the resolution study, the cross-check)."""
    f = list(values_coarse_to_fine)
    return richardson(f[-2:] if coarse_unresolved else f)


# ---- the claims' fits, by name (``Claim.fit``) ----------------------------------------------------------
# Each maps (x, y, u) — the sweep parameter, the observable and its per-point standard error (NaN where
# none) — to (value, standard error).  ``mesh_variation`` is not a fit of a sweep (repro.evaluate).

def _at_point(u: float) -> float:
    return float(u) if math.isfinite(u) else 0.0


def _value(x: np.ndarray, y: np.ndarray, u: np.ndarray) -> tuple[float, float]:
    """The observable at the single scene of the set."""
    return float(y[0]), _at_point(u[0])


def _least(x: np.ndarray, y: np.ndarray, u: np.ndarray) -> tuple[float, float]:
    """A lower bound's least favourable point: the minimum over the sweep."""
    i = int(np.nanargmin(y))
    return float(y[i]), _at_point(u[i])


def _most(x: np.ndarray, y: np.ndarray, u: np.ndarray) -> tuple[float, float]:
    """An upper bound's least favourable point: the maximum over the sweep."""
    i = int(np.nanargmax(y))
    return float(y[i]), _at_point(u[i])


def _spread(x: np.ndarray, y: np.ndarray, u: np.ndarray) -> tuple[float, float]:
    """Relative spread (max − min)/|mean| over the sweep; its regression error is taken as 0 (the
    discretization error, from the ladder, is its uncertainty)."""
    return float((y.max() - y.min()) / abs(float(np.mean(y)))), 0.0


def _power_law(x: np.ndarray, y: np.ndarray, u: np.ndarray) -> tuple[float, float]:
    """Exponent p of y ∝ x^p (``fit_power_law``), its regression error combined with the per-point
    errors u_i propagated linearly: ∂p/∂(ln y_i) = (ln x_i − mean ln x)/S_xx (u_i = 0 where NaN)."""
    f = fit_power_law(x, y)
    lx = np.log(np.asarray(x, dtype=float))
    w = (lx - lx.mean()) / float(((lx - lx.mean()) ** 2).sum())
    rel = np.where(np.isfinite(u), u, 0.0) / np.asarray(y, dtype=float)
    return f.value, math.hypot(f.stderr, float(np.sqrt(np.sum((w * rel) ** 2))))


FITS = {"value": _value, "greater": _least, "less": _most, "spread": _spread, "power_law": _power_law}


def claim_number(fit: str, x: np.ndarray, y: np.ndarray, u: np.ndarray) -> tuple[float, float]:
    """The number a claim's ``fit`` makes of one ladder level's sweep, with its regression error."""
    return FITS[fit](np.asarray(x, dtype=float), np.asarray(y, dtype=float), np.asarray(u, dtype=float))


#: How the observable on the claim's scenes (a) relates to the reference state's (b).
COMBINES: dict[str, Callable[[float, float], float]] = {
    "ratio": lambda a, b: a / b,
    "gain_fraction": lambda a, b: (b - a) / abs(b),
    "difference": lambda a, b: a - b,
    "abs_difference": lambda a, b: abs(a - b),
}
