"""Buckling threshold ε_c of the planar ribbon: the ``buckling`` state of the ``fem`` solver.

Model (Xin & Davidovitch Part II, Sec. II around Eq. 4, "ε_c ≈ 10⁻⁶ for any L̃ ≳ 4", λ_c ≈ W/3; Part I's
linear stability analysis).  With the planar stress s_ij = σ_ij/T of the unit load (``fem`` planar
state, divided by the scene's T̃) and ε = B/(T W²), the planar state is unstable iff

    ε a(ζ, ζ) + g(ζ, ζ) < 0   for some ζ with ζ = ∂ₓζ = 0 at x = ±L̃/2 (long edges free),

a = Kirchhoff bending form (with the Poisson term), g = ∫ s_ij ∂_iζ ∂_jζ (``solvers.fem.plate``), so

    ε_c = max μ,   −G v = μ A v   (``solvers.fem.eigen``; certified by Sylvester inertia counts).

Discretization: BFS (bicubic Hermite, H²-conforming) on a tensor mesh graded towards the clamps and
uniform across the width (``plate_nodes``; the threshold mode is a mid-width bulk mode).  The problem
commutes with the mirrors x ↦ −x and y ↦ −y (the planar stress has s_xx, s_yy even in x and y, s_xy
odd in both), so the space splits exactly into four parity classes (px, py) that are solved separately;
the union of their spectra is the full-domain spectrum (tested).
NOTE: the sampled planar stress is symmetrized over the four mirror images before use; the relative
size of the antisymmetric part that this removes is reported as ``certificate["prestress_asymmetry"]``.

Observables in ``Solution.diagnostics`` (mode 0 unless named): ``eps_c``, ``gap_ratio`` (μ₂/μ₁),
``gap_ratio_same_class`` (next μ of mode 0's parity class / μ₁), ``pair_splitting`` (1 − μ/μ₁ for the top
μ of the opposite x-parity: the even/odd pair of the two clamp zones), ``wavelength_zero_crossings``
and ``wavelength_spectral`` (of ζ(x_peak, y)),
``peak_distance_from_clamp``, ``parity_x``, ``parity_y``, ``corner_fraction`` (share of ∫ζ² within
``CORNER_RADIUS`` of the clamped corners), ``edge_amplitude`` (max |ζ| on the free edges / max |ζ|).
``Spectrum.kinds[k]`` is "corner" when corner_fraction > ``CORNER_SHARE``, else "bulk".

Bending form: with ζ = ∂ₓζ = 0 on the clamps the Gaussian-curvature part of a is a free-edge boundary
integral; the ribbon's mode has |ζ| ≈ 3·10⁻⁴ on the free edges, and ``form="laplacian"`` (the paper's
∫ B(∇²ζ)², Eq. 2) gives the same ε_c to 7 digits (benchmarks/RESULTS_buckling_fem.md).  It is not so for
modes reaching a free edge (tests), so the full form is the default.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import scipy.sparse as sp

from solvers.api import Resolution, Scene, Solution, SolveMeta, Spectrum
from solvers.fem.eigen import EigenResult, smallest_positive_reciprocal
from solvers.fem.mesh import CLAMP_BAND, plate_nodes
from solvers.fem.plate import FORMS, PrestressField, TensorPlate

__all__ = [
    "PARITY_CLASSES",
    "CORNER_RADIUS",
    "CLAMP_BAND",
    "plate_nodes",
    "planar_prestress",
    "symmetrize",
    "Threshold",
    "threshold",
    "solve",
]

#: Mirror-parity classes (px, py): +1 even, −1 odd in x resp. y.
PARITY_CLASSES: tuple[tuple[int, int], ...] = ((1, 1), (-1, 1), (1, -1), (-1, -1))
#: Radius (units of W) around a clamped corner within which a mode's ζ² counts as "corner".
CORNER_RADIUS = 0.1
#: A mode is "corner" when more than this share of ∫ζ² lies within CORNER_RADIUS of the corners.
CORNER_SHARE = 0.5
def planar_prestress(scene: Scene, resolution: Resolution) -> tuple[PrestressField, Solution]:
    """s_ij = σ_ij / T̃ from the ``fem`` planar state (through the public interface only)."""
    from solvers import get_solver

    planar = get_solver("fem").solve(scene.replace(state="planar"), resolution)
    T = scene.T

    def s(x: np.ndarray, y: np.ndarray) -> np.ndarray:
        return np.asarray(planar.sample_stress(x, y)) / T

    return s, planar


def symmetrize(S: np.ndarray, nqx: int, nqy: int) -> tuple[np.ndarray, float]:
    """Project s (3, nqx·nqy) on a mirror-symmetric tensor grid onto its symmetric part.

    s_xx, s_yy → even in x and y; s_xy → odd in x and y.  Returns the projection and the relative norm
    of what was removed.
    """
    R = S.reshape(3, nqx, nqy)
    out = np.empty_like(R)
    for c, sign in ((0, 1.0), (1, 1.0), (2, -1.0)):
        r = R[c]
        out[c] = 0.25 * (r + sign * r[::-1, :] + sign * r[:, ::-1] + r[::-1, ::-1])
    removed = float(np.linalg.norm(out - R) / max(np.linalg.norm(R), 1e-300))
    return out.reshape(3, -1), removed


@dataclass
class Threshold:
    """All that the threshold computation produced (``threshold``).

    ``mu`` (k,) descending over all classes; ``modes`` lists (class index, coefficient vector) per μ;
    ``plate`` and ``bases`` (Qx, Qy per class) evaluate them.
    """

    mu: np.ndarray
    modes: list[tuple[int, np.ndarray]]
    plate: TensorPlate
    bases: list[tuple[sp.csr_matrix, sp.csr_matrix]]
    classes: list[tuple[int, int]]
    certificate: dict[str, Any] = field(default_factory=dict)
    n_dofs: int = 0
    _scale: dict[int, float] = field(default_factory=dict)

    def evaluate(self, k: int, x: np.ndarray, y: np.ndarray, *, normalized: bool = True) -> np.ndarray:
        """ζ_k at scattered points, normalized to max |ζ_k| = 1 (positive at the maximum)."""
        c, v = self.modes[k]
        Qx, Qy = self.bases[c]
        z = self.plate.evaluate(v, Qx, Qy, x, y)
        return z * self.scale(k) if normalized else z

    def grid(self, k: int, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Normalized ζ_k on the tensor grid x × y, shape (len(x), len(y))."""
        c, v = self.modes[k]
        Qx, Qy = self.bases[c]
        return self.plate.evaluate_grid(v, Qx, Qy, x, y) * self.scale(k)

    def scale(self, k: int) -> float:
        """1/ζ_k at its maximum of |ζ_k|: grid search on 4 sub-lines per cell, then a local polish."""
        if k not in self._scale:
            from scipy.optimize import minimize

            c, v = self.modes[k]
            Qx, Qy = self.bases[c]
            xs, ys = _fine_lines(self.plate.x_nodes), _fine_lines(self.plate.y_nodes)
            Z = self.plate.evaluate_grid(v, Qx, Qy, xs, ys)
            i, j = np.unravel_index(np.argmax(np.abs(Z)), Z.shape)
            sign = np.sign(Z[i, j])
            lo = np.array([self.plate.x_nodes[0], self.plate.y_nodes[0]])
            hi = np.array([self.plate.x_nodes[-1], self.plate.y_nodes[-1]])

            def minus_abs(p: np.ndarray) -> float:
                q = np.clip(p, lo, hi)
                return -sign * float(self.plate.evaluate(v, Qx, Qy, q[:1], q[1:])[0])

            opt = minimize(minus_abs, np.array([xs[i], ys[j]]), method="Nelder-Mead",
                           options=dict(xatol=1e-10, fatol=1e-14 * abs(Z[i, j]), maxiter=400))
            peak = max(abs(Z[i, j]), -float(opt.fun))
            self._scale[k] = sign / peak
        return self._scale[k]


def _fine_lines(nodes: np.ndarray, sub: int = 4) -> np.ndarray:
    t = np.linspace(0.0, 1.0, sub + 1)[:-1]
    return np.concatenate([(nodes[:-1, None] + np.diff(nodes)[:, None] * t[None, :]).ravel(), nodes[-1:]])


def threshold(
    L: float,
    nu: float,
    prestress: PrestressField | np.ndarray,
    x_nodes: np.ndarray,
    y_nodes: np.ndarray,
    *,
    n_modes: int = 6,
    form: str = "full",
    symmetry: bool = True,
    symmetrize_prestress: bool = True,
    clamp_x: bool = True,
) -> Threshold:
    """ε-eigenvalues μ of −G v = μ A v on the BFS tensor mesh, largest first.

    Parameters
    ----------
    L, nu : float
        Aspect ratio L̃ (the mesh must span [−L̃/2, L̃/2] × [−½, ½]) and Poisson ratio ν.
    prestress : PrestressField or ndarray (3, n_q)
        s_ij in units of T at the plate's quadrature points (or a callable).
    x_nodes, y_nodes : ndarray
        Mesh lines (mirror-symmetric if ``symmetry``).
    n_modes : int
        Number of eigenpairs returned (over all classes).
    form : {"full", "laplacian"}
        Bending form (``solvers.fem.plate``).
    symmetry : bool
        Split into the four mirror-parity classes (else: one full-domain solve, class (0, 0)).
    symmetrize_prestress : bool
        Project the sampled prestress onto its mirror-symmetric part (needed when ``symmetry``).
    clamp_x : bool
        Impose ζ = ∂ₓζ = 0 on x = ±L̃/2 (always for the ribbon; off only for verification set-ups).
    """
    if form not in FORMS:
        raise ValueError(f"form must be one of {FORMS}, got {form!r}")
    plate = TensorPlate(np.asarray(x_nodes, float), np.asarray(y_nodes, float))
    X, Y, _ = plate.quadrature_points()
    S = np.asarray(prestress(X, Y) if callable(prestress) else prestress, dtype=float)
    cert: dict[str, Any] = {}
    if symmetrize_prestress or symmetry:
        S, asym = symmetrize(S, plate.space_x.quadrature()[0].size, plate.space_y.quadrature()[0].size)
        cert["prestress_asymmetry"] = asym
    classes: list[tuple[int, int]] = list(PARITY_CLASSES) if symmetry else [(0, 0)]
    bases, results = [], []
    mu_guess = None
    n_dofs = 0
    for px, py in classes:
        Qx = plate.space_x.subspace(clamp_ends=clamp_x, parity=px if symmetry else None)
        Qy = plate.space_y.subspace(parity=py if symmetry else None)
        A = plate.bending_matrix(nu, Qx, Qy, form)
        G = plate.geometric_matrix(S, Qx, Qy)
        res: EigenResult = smallest_positive_reciprocal(A, G, n_modes, mu_guess=mu_guess)
        if res.mu.size:
            mu_guess = float(res.mu[0]) if mu_guess is None else max(mu_guess, float(res.mu[0]))
        bases.append((Qx, Qy))
        results.append(res)
        n_dofs += A.shape[0]
    entries = [(float(m), c, r.vectors[:, i]) for c, r in enumerate(results) for i, m in enumerate(r.mu)]
    entries.sort(key=lambda e: -e[0])
    entries = entries[:n_modes]
    cert["classes"] = {str(cl): r.certificate for cl, r in zip(classes, results)}
    cert["certified"] = all(r.certificate.get("certified", False) for r in results)
    cert["stable"] = all(r.certificate.get("stable", False) for r in results)
    cert["max_residual"] = max(max(r.certificate.get("residuals") or [0.0]) for r in results)
    msgs = [
        f"{cl}: {r.certificate.get('message')}"
        for cl, r in zip(classes, results)
        if not r.certificate.get("certified")
    ]
    cert["message"] = "; ".join(msgs) if msgs else "all classes certified"
    return Threshold(
        mu=np.array([e[0] for e in entries]),
        modes=[(e[1], e[2]) for e in entries],
        plate=plate,
        bases=bases,
        classes=classes,
        certificate=cert,
        n_dofs=n_dofs,
    )


# --------------------------------------------------------------------------------------------------
# Observables
# --------------------------------------------------------------------------------------------------


def mode_observables(th: Threshold, k: int, L: float) -> dict[str, float]:
    """Observables of mode k (see module docstring)."""
    xs = np.linspace(-L / 2, L / 2, 1601)
    ys = np.linspace(-0.5, 0.5, 401)
    Z = th.grid(k, xs, ys)
    i, j = np.unravel_index(np.argmax(np.abs(Z)), Z.shape)
    x_peak = xs[i]
    # an even number of samples: y = 0 (an exact zero of y-odd modes) is not a sample
    yy = np.linspace(-0.5, 0.5, 2000)
    prof = th.grid(k, np.array([x_peak]), yy)[0]
    s = np.sign(prof)
    idx = np.nonzero(s[:-1] * s[1:] < 0)[0]
    zc = yy[idx] - prof[idx] * (yy[idx + 1] - yy[idx]) / (prof[idx + 1] - prof[idx])
    # NOTE: only crossings inside the span where |ζ| > 0.2 max count: the mode is localized across the
    # width and the crossings of its exponentially small tails carry no wavelength.
    big = yy[np.abs(prof) > 0.2 * np.abs(prof).max()]
    zc = zc[(zc >= big.min()) & (zc <= big.max())]
    lam_zc = float(2.0 * np.mean(np.diff(zc))) if zc.size >= 2 else float("nan")
    # spectral: peak of the zero-padded, Hann-windowed transform of ζ(x_peak, y)
    n_pad = 1 << 15
    spec = np.abs(np.fft.rfft(prof * np.hanning(prof.size), n_pad))
    kk = 2 * np.pi * np.fft.rfftfreq(n_pad, d=yy[1] - yy[0])
    spec[kk < 2 * np.pi / 2.0] = 0.0  # ignore wavelengths longer than twice the width
    lam_sp = float(2 * np.pi / kk[np.argmax(spec)])
    # corner share of ∫ ζ² (tensor quadrature)
    X, Y, w = th.plate.quadrature_points()
    c, v = th.modes[k]
    Qx, Qy = th.bases[c]
    qx, qy = th.plate.space_x.quadrature()[0], th.plate.space_y.quadrature()[0]
    zq = th.plate.evaluate_grid(v, Qx, Qy, qx, qy).ravel()
    r = np.hypot(L / 2 - np.abs(X), 0.5 - np.abs(Y))
    e2 = w * zq**2
    corner = float(e2[r < CORNER_RADIUS].sum() / e2.sum())
    px, py = th.classes[c]
    if (px, py) == (0, 0):  # no symmetry split: measure parities
        zf = th.grid(k, xs[::-1], ys)
        px = 1 if np.linalg.norm(zf - Z) < np.linalg.norm(zf + Z) else -1
        zf = th.grid(k, xs, ys[::-1])
        py = 1 if np.linalg.norm(zf - Z) < np.linalg.norm(zf + Z) else -1
    return {
        "wavelength_zero_crossings": lam_zc,
        "wavelength_spectral": lam_sp,
        "n_zero_crossings": float(zc.size),
        "x_peak": float(x_peak),
        "y_peak": float(ys[j]),
        "peak_distance_from_clamp": float(L / 2 - abs(x_peak)),
        "parity_x": float(px),
        "parity_y": float(py),
        "corner_fraction": corner,
        "edge_amplitude": float(np.abs(Z[:, [0, -1]]).max() / np.abs(Z).max()),
    }


def solve(scene: Scene, resolution: Resolution) -> Solution:
    """ε_c and the buckling modes of the planar state of ``scene`` (``state="buckling"``)."""
    t0 = time.perf_counter()
    prestress, planar = planar_prestress(scene, resolution)
    x, y = plate_nodes(scene.L, resolution, "graded")
    th = threshold(scene.L, scene.nu, prestress, x, y, n_modes=int(scene.n_modes))
    cert = dict(th.certificate)
    messages = []
    if not planar.meta.converged:
        messages.append(f"planar state not converged: {planar.meta.message}")
    if not cert["certified"]:
        messages.append(f"eigen solve not certified: {cert['message']}")
    scalars: dict[str, float] = {}
    kinds: list[str] = []
    profiles: dict[str, tuple[np.ndarray, np.ndarray]] = {}
    if th.mu.size:
        scalars["eps_c"] = float(th.mu[0])
        if th.mu.size > 1:
            scalars["gap_ratio"] = float(th.mu[1] / th.mu[0])
        cls = [th.classes[c] for c, _ in th.modes]
        same = [m for m, c in zip(th.mu[1:], cls[1:]) if c == cls[0]]
        if same:
            scalars["gap_ratio_same_class"] = float(same[0] / th.mu[0])
        partner = [m for m, c in zip(th.mu, cls) if c == (-cls[0][0], cls[0][1])]
        if partner:
            scalars["pair_splitting"] = float(1.0 - partner[0] / th.mu[0])
        obs = [mode_observables(th, k, scene.L) for k in range(th.mu.size)]
        scalars.update(obs[0])
        kinds = ["corner" if o["corner_fraction"] > CORNER_SHARE else "bulk" for o in obs]
        cert["modes"] = obs
        yy = np.linspace(-0.5, 0.5, 401)
        profiles["mode0_at_x_peak"] = (yy, th.evaluate(0, np.full_like(yy, obs[0]["x_peak"]), yy))
    elif cert.get("stable"):
        messages.append("no positive eigenvalue: planar state stable for every ε > 0 (certified)")
    spectrum = Spectrum(
        values=th.mu,
        sample_mode=lambda k, xq, yq: th.evaluate(int(k), np.asarray(xq), np.asarray(yq)),
        certificate=cert,
        kinds=kinds,
    )
    converged = planar.meta.converged and bool(cert["certified"])
    meta = SolveMeta(
        solver="fem",
        converged=converged,
        iterations=sum(len(c.get("shift_search", [])) for c in cert["classes"].values()),
        residual=float(cert["max_residual"]),
        n_dofs=th.n_dofs,
        wall_time=time.perf_counter() - t0,
        message="; ".join(messages) if messages else "certified",
        extra={
            "element": "BFS (bicubic Hermite, H²-conforming), tensor mesh",
            "nx": len(x) - 1,
            "ny": len(y) - 1,
            "planar_n_dofs": planar.meta.n_dofs,
            "realized_tension": planar.realized_tension,
        },
    )
    return Solution(
        scene=scene,
        resolution=resolution,
        meta=meta,
        points=planar.points,
        triangles=planar.triangles,
        sample_stress=planar.sample_stress,
        sample_displacement=planar.sample_displacement,
        energy=planar.energy,
        realized_tension=planar.realized_tension,
        spectrum=spectrum,
        diagnostics=scalars,
        profiles=profiles,
    )
