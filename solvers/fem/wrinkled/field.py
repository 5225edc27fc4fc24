"""Fields of the wrinkled state on the full sheet from bicubic Hermite (BFS) coefficients.

``WrinkledField`` samples u_x, u_y, ζ and the FvK membrane stress (Xin & Davidovitch, Part II, Sec. II,
Eqs. 1–3: ε_ij = ½(∂_i u_j + ∂_j u_i) + ½ ∂_iζ ∂_jζ, plane-stress Hooke) at scattered points;
``wrinkle_count`` reads λ = |y⁺ − y⁻| and the number of half-waves off a profile ζ(0, y) (Sec. V);
``prolong`` carries the coefficients of a field to finer mesh lines (mesh sequencing).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from solvers.fem.fvk import FIELDS
from solvers.fem.plate import HermiteSpace1D

__all__ = ["WrinkledField", "wrinkle_count", "prolong"]


@dataclass(frozen=True)
class WrinkledField:
    """u_x, u_y, ζ and the membrane stress N on the full sheet from full Hermite coefficients.

    ``raw[f]`` has shape (2 (n_x + 1), 2 (n_y + 1)) (``FvKProblem.raw``).
    """

    x_nodes: np.ndarray
    y_nodes: np.ndarray
    raw: dict[str, np.ndarray]
    nu: float

    def _spaces(self) -> tuple[HermiteSpace1D, HermiteSpace1D]:
        return HermiteSpace1D(self.x_nodes), HermiteSpace1D(self.y_nodes)

    def derivative(self, f: str, x: np.ndarray, y: np.ndarray, dx: int = 0, dy: int = 0) -> np.ndarray:
        """∂ₓ^dx ∂_y^dy of field f at scattered points, shape (n,)."""
        sx, sy = self._spaces()
        x = np.asarray(x, float).ravel()
        y = np.asarray(y, float).ravel()
        Bx = sx.evaluate(x, dx)
        By = sy.evaluate(y, dy)
        return np.asarray(By.multiply(Bx @ self.raw[f]).sum(axis=1)).ravel()

    def displacement(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """(3, n): u_x, u_y, ζ (units of W)."""
        return np.stack([self.derivative(f, x, y) for f in FIELDS])

    def stress(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """(3, n): N_xx, N_yy, N_xy = C : ε with the FvK strain (units of Y)."""
        d = {(f, a, b): self.derivative(f, x, y, a, b) for f in FIELDS for a, b in ((1, 0), (0, 1))}
        zx, zy = d["zeta", 1, 0], d["zeta", 0, 1]
        exx = d["ux", 1, 0] + 0.5 * zx**2
        eyy = d["uy", 0, 1] + 0.5 * zy**2
        gxy = d["ux", 0, 1] + d["uy", 1, 0] + zx * zy
        k = 1.0 / (1.0 - self.nu**2)
        return np.stack([k * (exx + self.nu * eyy), k * (eyy + self.nu * exx), 0.5 * k * (1 - self.nu) * gxy])

    def center_profile(self, n: int = 4001) -> tuple[np.ndarray, np.ndarray]:
        """ζ(0, y) on n points across the width."""
        y = np.linspace(-0.5, 0.5, n)
        return y, self.derivative("zeta", np.zeros_like(y), y)


def wrinkle_count(y: np.ndarray, z: np.ndarray) -> tuple[float, int]:
    """(λ, half-waves) of a profile ζ(0, y), sampled on the increasing grid y.

    λ = |y⁺ − y⁻|, the zero crossings bracketing the crest nearest y = 0 (Part II, Sec. V; the rule of
    ``repro/observables/wrinkled.py``, one rule for both parities: for a y-odd profile ζ(0, 0) = 0 and
    the crest is beside the centre), a half period; half-waves: the sign changes between the lobes with
    |ζ| above 1 % of its maximum, plus one.  NaN, 0 for a flat profile.
    """
    a = np.abs(z)
    amp = float(a.max()) if a.size else 0.0
    if amp <= 1e-12:
        return math.nan, 0
    s = np.sign(z)
    idx = np.nonzero(s[:-1] * s[1:] < 0)[0]
    zc = y[idx] - z[idx] * (y[idx + 1] - y[idx]) / (z[idx + 1] - z[idx])
    exact = np.nonzero(s[1:-1] == 0)[0] + 1  # a sample exactly at a zero (y = 0 of a y-odd profile)
    zc = np.sort(np.concatenate([zc, y[exact[s[exact - 1] * s[exact + 1] < 0]]]))
    inner = np.nonzero((a[1:-1] >= a[:-2]) & (a[1:-1] >= a[2:]) & (a[1:-1] >= 0.25 * amp))[0] + 1
    crest = y[inner[np.argmin(np.abs(y[inner]))]] if inner.size else y[int(np.argmax(a))]
    below, above = zc[zc < crest], zc[zc > crest]
    lam = float(above.min() - below.max()) if below.size and above.size else math.nan
    sig = s[a > 0.01 * amp]
    n_half = int(np.count_nonzero(sig[1:] != sig[:-1]) + 1) if sig.size else 0
    return lam, n_half


def prolong(raw: dict[str, np.ndarray], coarse: tuple[np.ndarray, np.ndarray],
            fine: tuple[np.ndarray, np.ndarray]) -> dict[str, np.ndarray]:
    """Hermite coefficients on the fine mesh lines of the coarse fields: their values, ∂ₓ, ∂_y and ∂ₓ∂_y
    at the fine nodes (exact where the coarse field is cubic across a fine cell, interpolation else)."""
    cx, cy = HermiteSpace1D(coarse[0]), HermiteSpace1D(coarse[1])
    fx, fy = fine
    Ex = [cx.evaluate(fx, d) for d in (0, 1)]
    Ey = [cy.evaluate(fy, d) for d in (0, 1)]
    out = {}
    for f, C in raw.items():
        F = np.zeros((2 * fx.size, 2 * fy.size))
        for a in (0, 1):
            for b in (0, 1):
                F[a::2, b::2] = np.asarray(Ex[a] @ (Ey[b] @ C.T).T)
        out[f] = F
    return out
