"""Relaxed (tension-field) small-strain membrane energy: Pipkin's relaxation of plane-stress Hooke.

Model (Xin & Davidovitch, Part II, Sec. II.B "asymptotic compression-free stress field", Eq. 8; the
ε = 0 limit of Sec. IV).  A sheet with stretching modulus Y and no bending rigidity wastes any
compression into free, arbitrarily fine out-of-plane undulations.  Its energy density, as a function of
the in-plane small strain ε = sym ∇u with principal values e₁ ≥ e₂ and principal directions n₁, n₂, is
the Pipkin relaxation of the plane-stress Hookean density (Pipkin, IMA J. Appl. Math. 36, 85 (1986);
Steigmann, Proc. R. Soc. A 429, 141 (1990))::

    taut      e₂ > −ν e₁             w = Y/(2(1−ν²)) (e₁² + e₂² + 2ν e₁ e₂)     (Hooke, σ₁, σ₂ > 0)
    wrinkled  e₁ > 0,  e₂ ≤ −ν e₁     w = ½ Y e₁²                                (σ = Y e₁ n₁⊗n₁)
    slack     e₁ ≤ 0                  w = 0                                      (σ = 0)

The density is convex, C¹ (the stress σ = ∂w/∂ε is continuous across the regime boundaries) but not
C²; it is positively homogeneous of degree 2 (w(λε) = λ² w(ε), λ ≥ 0) and isotropic.

Conventions (all functions are vectorized over trailing axes, e.g. (n_elements, n_quadrature)):

* strain ``gamma``: array (3, ...) of *engineering* components (ε_xx, ε_yy, γ_xy = 2 ε_xy), so that
  the stress is the plain gradient σ = ∂w/∂γ = (σ_xx, σ_yy, σ_xy) and the tangent the plain Hessian
  D = ∂²w/∂γ², (3, 3, ...), with the bilinear form δγᵀ D δγ = δε : C : δε.
* stresses are thickness-integrated, in units of Y when ``Y = 1`` (the project's units, ``solvers.api``).

The tangent returned in the wrinkled regime is the Hessian of ½ Y e₁², i.e.
D = Y [P₁⊗P₁ + e₁/(2(e₁ − e₂)) S⊗S] with P₁ = n₁⊗n₁, S = n₁⊗n₂ + n₂⊗n₁ (second-order perturbation
of the largest eigenvalue).  On a regime boundary the one-sided Hessian of the regime the classifier
picks is returned: an element of the B-subdifferential (Clarke generalized Hessian), which is what a
semismooth Newton method needs.  In the wrinkled regime D has no stiffness along n₂⊗n₂ and in the
slack regime D = 0: the tangent is rank deficient there; a regularization, if any, is the caller's
business (``solvers.fem.semismooth.semismooth_newton`` adds it to the Newton matrix only, never to
the energy).

Smoothed density (a numerical device for continuation, not a physical model).  With
a = (1+ν) e₁ and s = e₂ + ν e₁ the relaxed density is exactly

    w = Y/(2(1+ν)²) (a)₊² + Y/(2(1−ν²)) (s)₊²

(taut: the sum is Hooke; wrinkled: s ≤ 0 leaves ½ Y e₁²; slack: a, s ≤ 0).  ``smoothed_energy``
replaces (t)₊² by the C^∞ softplus square φ_h(t) = h² softplus(t/h)², softplus(x) = ln(1 + eˣ), of
width h (a strain).  φ_h is convex and non-decreasing, φ_h → (t)₊² as h → 0 with
φ_h(t) − (t)₊² = O(h²) and φ_h′(t) − 2 t₊ = O(h), both exponentially small for |t| ≫ h, so w_h → w
and σ_h → σ uniformly, with an error O(h) in the stress.
NOTE: the (1+ν) inside the first term is deliberate: it makes ∂w_h/∂e₁ = ∂w_h/∂e₂ at e₁ = e₂ (both
equal Y φ_h′((1+ν)m)/(2(1+ν)) there), so that w_h is C¹ — in fact C² with bounded divided difference
(f₁ − f₂)/(e₁ − e₂) — across isotropic strains; smoothing ½Y(e₁)₊² with the same width h would leave a
cone-like kink of size O(h) at isotropic strains.  It also makes w_h convex: its Hessian is
Σ φ_h″ ∇(·)∇(·)ᵀ ≥ 0 plus Y/(2(1+ν)) (φ_h′(a) − φ_h′(s)) ∇²R with R = (e₁ − e₂)/2 convex and a ≥ s.
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "SLACK",
    "WRINKLED",
    "TAUT",
    "REGIME_NAMES",
    "engineering_strain",
    "principal_strains",
    "classify",
    "hooke_energy",
    "hooke_stress",
    "hooke_tangent",
    "energy",
    "stress",
    "tangent",
    "elastic_strain",
    "softplus_square",
    "smoothed_energy",
    "smoothed_stress",
    "smoothed_tangent",
]

#: Regime codes (used in zone maps).
SLACK, WRINKLED, TAUT = 0, 1, 2
REGIME_NAMES = {SLACK: "slack", WRINKLED: "wrinkled", TAUT: "taut"}


def engineering_strain(grad: np.ndarray) -> np.ndarray:
    """Engineering strain γ = (ε_xx, ε_yy, γ_xy), shape (3, ...), of a displacement gradient.

    ``grad`` has shape (2, 2, ...) with grad[i, j] = ∂u_i/∂x_j.
    """
    return np.stack([grad[0, 0], grad[1, 1], grad[0, 1] + grad[1, 0]])


def principal_strains(gamma: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Principal strains e₁ ≥ e₂ and the direction n₁ = (cos θ, sin θ) of e₁.

    Parameters
    ----------
    gamma : ndarray, shape (3, ...)
        Engineering strain (ε_xx, ε_yy, γ_xy = 2 ε_xy).

    Returns
    -------
    e1, e2, c, s : ndarray, shape (...)
        e₁,₂ = m ± R with m = (ε_xx + ε_yy)/2, R = √(((ε_xx − ε_yy)/2)² + ε_xy²); n₁ = (c, s) with
        θ = ½ atan2(2 ε_xy, ε_xx − ε_yy) (n₁ = x̂ for an isotropic strain).
    """
    exx, eyy, exy = gamma[0], gamma[1], 0.5 * gamma[2]
    m = 0.5 * (exx + eyy)
    R = np.hypot(0.5 * (exx - eyy), exy)
    theta = 0.5 * np.arctan2(2.0 * exy, exx - eyy)
    return m + R, m - R, np.cos(theta), np.sin(theta)


def classify(gamma: np.ndarray, nu: float) -> np.ndarray:
    """Regime of each strain: ``TAUT`` if e₂ > −ν e₁, else ``WRINKLED`` if e₁ > 0, else ``SLACK``.

    Returns an int8 array of shape (...).
    """
    e1, e2, _, _ = principal_strains(gamma)
    reg = np.full(e1.shape, SLACK, dtype=np.int8)
    reg[e1 > 0.0] = WRINKLED
    reg[e2 > -nu * e1] = TAUT
    return reg


def _hooke_matrix(nu: float, Y: float) -> np.ndarray:
    """Plane-stress Hooke matrix (3, 3) in engineering Voigt form: σ = D γ."""
    f = Y / (1.0 - nu * nu)
    return f * np.array([[1.0, nu, 0.0], [nu, 1.0, 0.0], [0.0, 0.0, 0.5 * (1.0 - nu)]])


def hooke_energy(gamma: np.ndarray, nu: float, Y: float = 1.0) -> np.ndarray:
    """Plane-stress Hookean density w = Y/(2(1−ν²)) [ε_xx² + ε_yy² + 2ν ε_xx ε_yy + (1−ν)/2 γ_xy²]."""
    D = _hooke_matrix(nu, Y)
    return 0.5 * np.einsum("i...,ij,j...->...", gamma, D, gamma)


def hooke_stress(gamma: np.ndarray, nu: float, Y: float = 1.0) -> np.ndarray:
    """Plane-stress Hookean stress σ = D γ, shape (3, ...)."""
    return np.einsum("ij,j...->i...", _hooke_matrix(nu, Y), gamma)


def hooke_tangent(gamma: np.ndarray, nu: float, Y: float = 1.0) -> np.ndarray:
    """Plane-stress Hooke matrix broadcast to shape (3, 3, ...)."""
    D = _hooke_matrix(nu, Y)
    return np.broadcast_to(D.reshape((3, 3) + (1,) * (gamma.ndim - 1)), (3, 3) + gamma.shape[1:]).copy()


def energy(gamma: np.ndarray, nu: float, Y: float = 1.0) -> np.ndarray:
    """Relaxed energy density w(ε) (Pipkin), shape (...); see the module docstring."""
    e1, _, _, _ = principal_strains(gamma)
    reg = classify(gamma, nu)
    w = np.where(reg == TAUT, hooke_energy(gamma, nu, Y), 0.0)
    return np.where(reg == WRINKLED, 0.5 * Y * e1 * e1, w)


def stress(gamma: np.ndarray, nu: float, Y: float = 1.0) -> np.ndarray:
    """Relaxed stress σ = ∂w/∂γ = (σ_xx, σ_yy, σ_xy), shape (3, ...).

    Taut: Hooke.  Wrinkled: σ = Y e₁ n₁⊗n₁ (uniaxial tension along n₁).  Slack: 0.
    """
    e1, _, c, s = principal_strains(gamma)
    reg = classify(gamma, nu)
    sig = np.where(reg == TAUT, hooke_stress(gamma, nu, Y), 0.0)
    uni = Y * e1 * np.stack([c * c, s * s, c * s])
    return np.where(reg == WRINKLED, uni, sig)


def tangent(gamma: np.ndarray, nu: float, Y: float = 1.0, blend: float = 0.0) -> np.ndarray:
    """Generalized tangent D = ∂²w/∂γ² (one element of the Clarke generalized Hessian), (3, 3, ...).

    Wrinkled: D = Y [p₁p₁ᵀ + e₁/(2(e₁ − e₂)) ssᵀ] with the Voigt vectors p₁ = (c², s², cs) of n₁⊗n₁
    and s = (−2cs, 2cs, c² − s²) of n₁⊗n₂ + n₂⊗n₁ (n₂ = (−s, c)); positive semi-definite, rank 2.

    ``blend`` = κ > 0 returns instead, for e₁ > 0 and |e₂ + ν e₁| < κ e₁ (a band around the
    taut/wrinkled boundary), the convex combination θ D_taut + (1 − θ) D_wrinkled with
    θ = (1 + (e₂ + ν e₁)/(κ e₁))/2.  On the boundary itself this is an element of the Clarke
    generalized Hessian (the convex hull of the two one-sided Hessians); inside the band it is an
    approximation used only to stop semismooth Newton from chattering between the two regimes
    (``solvers.fem.semismooth.semismooth_newton`` drives κ → 0 before declaring convergence).  κ = 0: exact.
    """
    e1, e2, c, s = principal_strains(gamma)
    reg = classify(gamma, nu)
    D = np.where(reg == TAUT, hooke_tangent(gamma, nu, Y), 0.0)
    p1 = np.stack([c * c, s * s, c * s])
    sv = np.stack([-2.0 * c * s, 2.0 * c * s, c * c - s * s])
    # In the wrinkled regime e₁ − e₂ ≥ (1 + ν) e₁ > 0, so the ratio is bounded by 1/(1+ν); the
    # guard only protects the (discarded) other regimes from 0/0.
    gap = np.where(reg == WRINKLED, e1 - e2, 1.0)
    ratio = np.where(reg == WRINKLED, e1 / (2.0 * gap), 0.0)
    Dw = Y * (np.einsum("i...,j...->ij...", p1, p1) + ratio * np.einsum("i...,j...->ij...", sv, sv))
    D = np.where(reg == WRINKLED, Dw, D)
    if blend > 0.0:
        a = e2 + nu * e1
        band = (e1 > 0.0) & (np.abs(a) < blend * e1)
        if np.any(band):
            theta = 0.5 * (1.0 + a / (blend * np.where(band, e1, 1.0)))
            # Dw evaluated in the band: its ratio e₁/(2(e₁ − e₂)) is finite since e₁ − e₂ > 0 there
            ratio_b = np.where(band, e1 / (2.0 * np.where(band, e1 - e2, 1.0)), 0.0)
            Dwb = Y * (np.einsum("i...,j...->ij...", p1, p1)
                       + ratio_b * np.einsum("i...,j...->ij...", sv, sv))
            Db = theta * hooke_tangent(gamma, nu, Y) + (1.0 - theta) * Dwb
            D = np.where(band, Db, D)
    return D


def elastic_strain(gamma: np.ndarray, nu: float, Y: float = 1.0) -> np.ndarray:
    """Elastic (Hookean) part of the strain, ε_el = Hooke⁻¹(σ), engineering form (3, ...).

    Taut: ε_el = ε.  Wrinkled: ε_el = e₁ (n₁⊗n₁ − ν n₂⊗n₂).  Slack: 0.  The remainder
    ε − ε_el is the strain taken up by wrinkles (negative semi-definite); its yy component is
    −½ ⟨(∂_yζ)²⟩, the transverse length wasted per unit length (Eq. 9 and Eq. 12 of the paper).
    """
    sig = stress(gamma, nu, Y)
    sxx, syy, sxy = sig
    return np.stack([(sxx - nu * syy) / Y, (syy - nu * sxx) / Y, 2.0 * (1.0 + nu) * sxy / Y])


# ------------------------------------------------------------------------------------ smoothed density
def softplus_square(t: np.ndarray, h: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """φ_h(t) = h² softplus(t/h)² and its first two derivatives (see the module docstring).

    Parameters
    ----------
    t : ndarray
        Argument (a strain combination).
    h : float
        Smoothing width (same units as t), h > 0.

    Returns
    -------
    phi, dphi, d2phi : ndarray, shape of t
        φ_h = h² sp², φ_h′ = 2 h sp σ, φ_h″ = 2 (σ² + sp σ (1 − σ)), with sp = ln(1 + e^{t/h}) and
        σ = 1/(1 + e^{−t/h}) the logistic function (computed without overflow).
    """
    from scipy.special import expit  # scipy is a core dependency; imported here to keep the module light

    x = np.asarray(t, dtype=float) / h
    sp_ = np.logaddexp(0.0, x)
    sg = expit(x)
    return h * h * sp_ * sp_, 2.0 * h * sp_ * sg, 2.0 * (sg * sg + sp_ * sg * (1.0 - sg))


def _smoothed_parts(gamma: np.ndarray, nu: float, h: float, Y: float) -> dict[str, np.ndarray]:
    """Spectral derivatives f, f₁, f₂, f₁₁, f₁₂, f₂₂ and (f₁ − f₂)/(e₁ − e₂) of the smoothed density."""
    e1, e2, c, s = principal_strains(gamma)
    a = (1.0 + nu) * e1
    t = e2 + nu * e1
    pa, dpa, d2pa = softplus_square(a, h)
    pt, dpt, d2pt = softplus_square(t, h)
    k = 1.0 / (2.0 * (1.0 - nu * nu))
    # divided difference (φ′(a) − φ′(t))/(a − t), a − t = e₁ − e₂ ≥ 0; φ″ at the midpoint when a ≈ t
    gap = a - t
    close = gap < 1e-6 * h
    dd = np.where(close, softplus_square(0.5 * (a + t), h)[2], (dpa - dpt) / np.where(close, 1.0, gap))
    return {
        "f": Y * (pa / (2.0 * (1.0 + nu) ** 2) + k * pt),
        "f1": Y * (dpa / (2.0 * (1.0 + nu)) + k * nu * dpt),
        "f2": Y * k * dpt,
        "f11": Y * (0.5 * d2pa + k * nu * nu * d2pt),
        "f12": Y * k * nu * d2pt,
        "f22": Y * k * d2pt,
        "ratio": Y * dd / (2.0 * (1.0 + nu)),  # (f₁ − f₂)/(e₁ − e₂)
        "c": c,
        "s": s,
    }


def smoothed_energy(gamma: np.ndarray, nu: float, h: float, Y: float = 1.0) -> np.ndarray:
    """Smoothed relaxed density w_h = Y/(2(1+ν)²) φ_h((1+ν)e₁) + Y/(2(1−ν²)) φ_h(e₂ + νe₁), shape (...).

    See the module docstring; w_h → ``energy`` as h → 0.  ``h`` is the smoothing width (a strain).
    """
    return _smoothed_parts(gamma, nu, h, Y)["f"]


def smoothed_stress(gamma: np.ndarray, nu: float, h: float, Y: float = 1.0) -> np.ndarray:
    """σ_h = ∂w_h/∂γ = f₁ n₁⊗n₁ + f₂ n₂⊗n₂ (Voigt (σ_xx, σ_yy, σ_xy)), shape (3, ...)."""
    d = _smoothed_parts(gamma, nu, h, Y)
    c, s = d["c"], d["s"]
    p1 = np.stack([c * c, s * s, c * s])
    p2 = np.stack([s * s, c * c, -c * s])
    return d["f1"] * p1 + d["f2"] * p2


def smoothed_tangent(gamma: np.ndarray, nu: float, h: float, Y: float = 1.0) -> np.ndarray:
    """D_h = ∂²w_h/∂γ², shape (3, 3, ...), symmetric positive semi-definite.

    D_h = Σ_ij f_ij p_i p_jᵀ + (f₁ − f₂)/(2(e₁ − e₂)) s sᵀ with p₁, p₂ the Voigt vectors of n₁⊗n₁,
    n₂⊗n₂ and s that of n₁⊗n₂ + n₂⊗n₁ (the spectral-function Hessian; cf. ``tangent``).
    """
    d = _smoothed_parts(gamma, nu, h, Y)
    c, s = d["c"], d["s"]
    p1 = np.stack([c * c, s * s, c * s])
    p2 = np.stack([s * s, c * c, -c * s])
    sv = np.stack([-2.0 * c * s, 2.0 * c * s, c * c - s * s])

    def outer(u: np.ndarray, v: np.ndarray) -> np.ndarray:
        return np.einsum("i...,j...->ij...", u, v)

    return (d["f11"] * outer(p1, p1) + d["f12"] * (outer(p1, p2) + outer(p2, p1)) + d["f22"] * outer(p2, p2)
            + 0.5 * d["ratio"] * outer(sv, sv))
