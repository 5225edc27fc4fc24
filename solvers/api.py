"""The one interface shared by both solvers: Scene, Resolution, Solution, Solver.

Units and coordinates (Xin & Davidovitch, Part II, Sec. II, Eq. 3): lengths are in units of the width
W (so W = 1), in-plane stresses (thickness-integrated) in units of the stretching modulus Y, energies
in units of Y W².  The sheet occupies x ∈ [-L̃/2, L̃/2], y ∈ [-1/2, 1/2]; the short edges x = ±L̃/2 are
clamped (u_y = 0, ζ = 0, ∂ₓζ = 0), the long edges y = ±1/2 are free.

Dimensionless groups (Eq. 3): T̃ = T/Y, ε = B/(T W²), L̃ = L/W.  With B = Y t²/(12(1−ν²)) a thickness
t/W converts to ε = (t/W)² / (12 (1−ν²) T̃)  (``Scene.from_thickness``).

Loading modes:
  * ``"displacement"``: u_x(±L̃/2, y) = ±T̃ L̃/2 (Fig. 1 caption); the realized tension differs from T̃.
  * ``"load"``: each clamp is a rigid grip (u_x uniform along it, u_y = 0) pulled by a force T per unit
    width; the solver minimizes the enthalpy U = E − Work, Work = 2 T W u_x(L/2) (Eq. 1–2).

A scene is physical and discretization-free; the resolution is a separate argument.  A solver returns a
``Solution``: its fields on its own mesh, exposed through sampling functions so that observables are
computed the same way from either solver, plus ``SolveMeta`` (converged, iterations, residual, DOFs,
wall time).  A solver that did not converge says so in ``meta.converged``; it never raises for that.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import numbers
import time
from dataclasses import dataclass, field
from typing import Any, Callable, Mapping, Protocol, runtime_checkable

import numpy as np

__all__ = [
    "STATES",
    "LOADINGS",
    "CLAMPS",
    "TIERS",
    "PAPER_TRIANGLES_AT_L8",
    "STARTS",
    "start_wavenumber",
    "T_RANGE",
    "SEED_MAX",
    "SceneError",
    "NotSupported",
    "Scene",
    "Resolution",
    "SolveMeta",
    "Spectrum",
    "MinimumCertificate",
    "SADDLE_LOWER_BY",
    "saddle_below_minima",
    "budget_clock",
    "Branch",
    "Solution",
    "Solver",
]

STATES = ("planar", "buckling", "tension_field", "wrinkled")
LOADINGS = ("displacement", "load")
#: Short-edge conditions: "clamped" (u_y = 0, ζ = 0, ∂ₓζ = 0; the paper's) or "sliding" (u_y free:
#: the grips let the sheet contract, giving the uniform uniaxial state; a verification scene only).
CLAMPS = ("clamped", "sliding")

#: Paper's mesh density: 6.95e5 triangles on the L̃ = 8 sheet (Sec. III; App. A), scaled with area.
PAPER_TRIANGLES_AT_L8 = 695_000

#: Named resolution tiers: fraction of the paper's triangle density.  ``ci`` is sized for a 2-core
#: machine in seconds, ``standard`` for a minute, ``paper`` is the paper's density (on demand only).
TIERS: dict[str, float] = {"ci": 1.0 / 64.0, "standard": 1.0 / 8.0, "paper": 1.0}


#: Starts of the nonlinear wrinkled solve (``Scene.start``), besides ``"sine<k>"``.
STARTS = ("default", "threshold", "random")


def start_wavenumber(start: str) -> int | None:
    """k of a ``"sine<k>"`` start (k full periods of ζ₀ across the width), else None."""
    # ASCII digits only: str.isdigit also accepts "³" and "٣", which int() refuses or reads as 3
    if isinstance(start, str) and start.startswith("sine") and start[4:].isascii() and start[4:].isdigit():
        k = int(start[4:])
        return k if 1 <= k <= 200 else None
    return None


class SceneError(ValueError):
    """Invalid scene or resolution parameter; the message names the parameter and its valid range."""


class NotSupported(NotImplementedError):
    """The solver does not implement the requested state (the claim is then *skipped* for it)."""


#: Valid range of T̃ = T/Y.  NOTE: the floor is numerical, not physical: U ∝ T̃² (the observables report
#: U/T̃²), which underflows to 0 below T̃ ≈ 1e-154 (T̃ = 1e-200 divided by zero); 1e-12 keeps T̃² and
#: ε T̃² far inside the normal doubles, six decades below the smallest T̃ any claim or extreme uses (1e-6).
T_RANGE = (1e-12, 0.5)
#: Valid seeds: NumPy's classic seed range [0, 2³² − 1] (``default_rng`` refuses negative seeds).
SEED_MAX = 2**32 - 1


def _finite(name: str, value: float, valid: str = "") -> float:
    """``value`` as a plain float, -0.0 read as 0.0 (so that equal values give one key); a bool, a
    string or a non-finite value raises SceneError naming ``name`` (and its ``valid`` range)."""
    what = f"a real number in {valid}" if valid else "a finite real number"
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
        raise SceneError(f"{name} must be {what}, got {value!r}")
    try:
        v = float(value) + 0.0  # + 0.0: -0.0 becomes 0.0
    except (TypeError, ValueError, OverflowError):
        raise SceneError(f"{name} must be {what}, got {value!r}") from None
    if not math.isfinite(v):
        raise SceneError(f"{name} must be finite ({what}), got {value!r}")
    return v


def _integer(name: str, value: Any, lo: int, hi: int) -> int:
    """``value`` as a plain int in [lo, hi] (NumPy integers accepted, bools and floats refused)."""
    if (isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer))
            or not lo <= int(value) <= hi):
        raise SceneError(f"{name} must be an integer in [{lo}, {hi}], got {value!r}")
    return int(value)


def _choice(name: str, value: Any, options: tuple[str, ...]) -> str:
    """``value`` as a plain str, one of ``options``."""
    if not isinstance(value, str) or value not in options:
        raise SceneError(f"{name} must be one of {options}, got {value!r}")
    return str(value)


@dataclass(frozen=True)
class Scene:
    """One physical configuration of the stretched ribbon (dimensionless, W = 1).

    Parameters
    ----------
    Real parameters take int, float or NumPy reals (not bools or strings), integer ones int or NumPy
    integers (not bools or floats); each is stored as a plain Python value, so that equal scenes have
    one ``key()``.  Anything else raises ``SceneError`` naming the parameter and its valid range.

    state : {"planar", "buckling", "tension_field", "wrinkled"}
        Which state is asked for.
    L : float
        Aspect ratio L̃ = L/W, valid range [1, 1000].
    nu : float
        Poisson ratio ν, valid range [0, 0.5).
    T : float
        Tensile strain T̃ = T/Y, valid range [1e-12, 0.5) (``T_RANGE``; the floor keeps U ∝ T̃² a normal
        double).
    eps : float
        Inverse bendability ε = B/(T W²) ≥ 0.  ``wrinkled`` needs ε > 0, ``tension_field`` means ε = 0;
        ``planar`` does not depend on ε (Part I) and ``buckling`` computes ε_c, so both ignore it.
    loading : {"displacement", "load"}
        Displacement control or load control (rigid grips, enthalpy U = E − Work).
    clamp : {"clamped", "sliding"}
        Short-edge condition; "sliding" (u_y free at the grips) exists for verification only.
    n_modes : int
        Number of buckling modes to compute (≥ 1), for ``buckling``.
    seed : int
        Seed of any random perturbation (initial guesses of ``tension_field``/``wrinkled``), in
        [0, 2³² − 1].
    start : str
        Start of the nonlinear ``wrinkled`` solve (a path, not physics: wrinkle-number selection is
        path dependent, so a branch study solves one scene from several starts): ``"default"`` (the
        solver's documented path: continuation from the threshold mode), ``"threshold"`` (the threshold
        mode(s) plus seeded noise), ``"sine<k>"`` (ζ₀ ∝ b(x)·cos(2πk y): k full periods across the
        width, k in [1, 200]) or ``"random"`` (seeded noise only).  Other states ignore it.
    """

    state: str = "planar"
    L: float = 8.0
    nu: float = 0.4
    T: float = 0.01
    eps: float = 0.0
    loading: str = "load"
    clamp: str = "clamped"
    n_modes: int = 6
    seed: int = 0
    start: str = "default"

    def __post_init__(self) -> None:
        # Every field is normalised to a plain Python value (str, float, int), -0.0 to 0.0 and "sine07" to
        # "sine7", so that equal scenes get one key; anything else is refused naming the parameter.
        # NOTE: an already-valid scene's values are unchanged, and so is its key (results are keyed by it).
        state = _choice("state", self.state, STATES)
        loading = _choice("loading", self.loading, LOADINGS)
        clamp = _choice("clamp", self.clamp, CLAMPS)
        L = _finite("L (aspect ratio L̃)", self.L, "[1, 1000]")
        nu = _finite("nu (Poisson ratio ν)", self.nu, "[0, 0.5)")
        T = _finite("T (tensile strain T̃)", self.T, f"[{T_RANGE[0]:g}, {T_RANGE[1]:g})")
        eps = _finite("eps (ε = B/(T W²))", self.eps, "[0, ∞)")
        if not 1.0 <= L <= 1000.0:
            raise SceneError(f"L (aspect ratio L̃) must lie in [1, 1000], got {self.L!r}")
        if not 0.0 <= nu < 0.5:
            raise SceneError(f"nu (Poisson ratio ν) must lie in [0, 0.5), got {self.nu!r}")
        if not T_RANGE[0] <= T < T_RANGE[1]:
            raise SceneError(f"T (tensile strain T̃) must lie in [{T_RANGE[0]:g}, {T_RANGE[1]:g}), "
                             f"got {self.T!r}")
        if eps < 0.0:
            raise SceneError(f"eps (ε = B/(T W²)) must be ≥ 0, got {self.eps!r}")
        if state == "wrinkled" and eps <= 0.0:
            raise SceneError("eps (ε) must be > 0 for state 'wrinkled' (ε = 0 is 'tension_field')")
        if state == "tension_field" and eps != 0.0:
            raise SceneError("eps (ε) must be 0 for state 'tension_field' (use 'wrinkled' for ε > 0)")
        n_modes = _integer("n_modes", self.n_modes, 1, 200)
        seed = _integer("seed", self.seed, 0, SEED_MAX)
        k = start_wavenumber(self.start) if isinstance(self.start, str) else None
        if k is None and not (isinstance(self.start, str) and self.start in STARTS):
            raise SceneError(f"start must be one of {STARTS} or 'sine<k>' with k in [1, 200], "
                             f"got {self.start!r}")
        start = f"sine{k}" if k is not None else str(self.start)
        for name, v in (("state", state), ("loading", loading), ("clamp", clamp), ("L", L), ("nu", nu),
                        ("T", T), ("eps", eps), ("n_modes", n_modes), ("seed", seed), ("start", start)):
            object.__setattr__(self, name, v)

    @classmethod
    def from_thickness(cls, t_over_W: float, *, T: float = 0.01, nu: float = 0.4, **kw: Any) -> Scene:
        """Scene from a thickness t/W: B = Y t²/(12(1−ν²)) ⇒ ε = (t/W)²/(12(1−ν²)T̃)."""
        t = _finite("t_over_W (thickness t/W)", t_over_W, "(0, 1)")
        if not 0.0 < t < 1.0:
            raise SceneError(f"t_over_W (thickness t/W) must lie in (0, 1), got {t_over_W!r}")
        nu_ = _finite("nu (Poisson ratio ν)", nu, "[0, 0.5)")
        T_ = _finite("T (tensile strain T̃)", T, f"[{T_RANGE[0]:g}, {T_RANGE[1]:g})")
        if not 0.0 <= nu_ < 0.5:
            raise SceneError(f"nu (Poisson ratio ν) must lie in [0, 0.5), got {nu!r}")
        if not T_RANGE[0] <= T_ < T_RANGE[1]:
            raise SceneError(f"T (tensile strain T̃) must lie in [{T_RANGE[0]:g}, {T_RANGE[1]:g}), got {T!r}")
        return cls(T=T_, nu=nu_, eps=t * t / (12.0 * (1.0 - nu_ * nu_) * T_), **kw)

    @property
    def bending_modulus(self) -> float:
        """B/(Y W²) = ε T̃."""
        return self.eps * self.T

    def replace(self, **changes: Any) -> Scene:
        return dataclasses.replace(self, **changes)

    def as_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)

    def key(self) -> str:
        """Stable short hash of the scene's parameters (used to key results on disk)."""
        blob = json.dumps(self.as_dict(), sort_keys=True, default=repr)
        return hashlib.sha1(blob.encode()).hexdigest()[:12]


@dataclass(frozen=True)
class Resolution:
    """Discretization request, separate from the scene.

    ``level`` is the refinement level: level 0 is the tier's base density, each level up halves the mesh
    size (×4 triangles).  ``n_triangles(L)`` is the triangle budget over the whole sheet; each solver maps
    it onto its own mesh (it may grade the mesh towards the clamped corners with the same budget).
    ``triangles`` fixes the budget instead (off the tier grid: a benchmark's or a solver's own mesh);
    ``Resolution.budget(n)`` makes one.
    """

    tier: str = "ci"
    level: int = 0
    triangles: int | None = None

    def __post_init__(self) -> None:
        # normalised to plain str / int (one key per resolution), else refused naming the parameter
        tier = _choice("tier", self.tier, tuple(TIERS))
        level = _integer("level", self.level, -6, 4)
        triangles = self.triangles
        if triangles is not None:
            if (isinstance(triangles, (bool, np.bool_)) or not isinstance(triangles, (int, np.integer))
                    or not 8 <= int(triangles) <= 10**8):
                raise SceneError(f"triangles must be an integer in [8, 1e8] or None, got {triangles!r}")
            triangles = int(triangles)
        for name, v in (("tier", tier), ("level", level), ("triangles", triangles)):
            object.__setattr__(self, name, v)

    @classmethod
    def budget(cls, n_triangles: int, tier: str = "ci") -> "Resolution":
        """A resolution of exactly ``n_triangles`` on the whole sheet, whatever L̃."""
        return cls(tier, 0, int(n_triangles))

    def n_triangles(self, L: float) -> int:
        """Triangle budget on the full L̃ × 1 sheet: 6.95e5·(L̃/8)·tier_fraction·4^level (or ``triangles``)."""
        if self.triangles is not None:
            return int(self.triangles)
        return max(8, int(round(PAPER_TRIANGLES_AT_L8 * (L / 8.0) * TIERS[self.tier] * 4.0**self.level)))

    def h(self, L: float) -> float:
        """Nominal mesh size (edge of an equilateral triangle of the budgeted area)."""
        area = L / self.n_triangles(L)
        return math.sqrt(4.0 * area / math.sqrt(3.0))

    def key(self) -> str:
        return f"{self.tier}{self.level:+d}" if self.triangles is None else f"n{int(self.triangles)}"


@dataclass(frozen=True)
class SolveMeta:
    """What a solve did: convergence is reported, never assumed.  Frozen, as ``Solution`` (a record; a
    copy with one field changed is ``dataclasses.replace``); ``extra`` is the solver's own notes."""

    solver: str
    converged: bool
    iterations: int
    residual: float
    n_dofs: int
    wall_time: float
    message: str = ""
    extra: dict[str, Any] = field(default_factory=dict)


@dataclass
class Spectrum:
    """Buckling spectrum: ε-eigenvalues (descending, ε_c = values[0]) and their modes.

    ``sample_mode(k, x, y)`` returns ζ_k at points (shape (n,)), normalized to max |ζ_k| = 1.
    ``certificate`` holds the checks of the eigen solve (inertia counts, residual norms).
    ``kinds`` classifies each mode ("bulk" or "corner").
    """

    values: np.ndarray
    sample_mode: Callable[[int, np.ndarray, np.ndarray], np.ndarray]
    certificate: dict[str, Any] = field(default_factory=dict)
    kinds: list[str] = field(default_factory=list)


@dataclass(frozen=True)
class MinimumCertificate:
    """Evidence that a returned state is a local minimum of the *full-space* energy, not a saddle.

    ``gradient_norm`` is ‖∇U‖ at the returned state in the solver's own (documented) norm, relative to
    the load scale; ``n_negative`` the number of negative eigenvalues of the constrained full-space
    Hessian, counted by inertia (Sylvester's law on an LDLᵀ factorization), whatever symmetry class the
    solve itself used (``symmetry``: e.g. "quarter, y-even", "half", "full").  ``certified`` is
    "gradient small and n_negative == 0".
    """

    gradient_norm: float
    n_negative: int
    symmetry: str
    certified: bool
    lowest_eigenvalue: float = math.nan
    note: str = ""


#: A converged saddle is left (solved on in a larger space) when it lies below every certified minimum by
#: more than this fraction of |U| — the round-off of U, so a tie is not a reason.
SADDLE_LOWER_BY = 1e-12


def saddle_below_minima(saddle_energy: float, minimum_energies: list[float]) -> bool:
    """True when a converged saddle of energy ``saddle_energy`` lies below every certified minimum by
    more than ``SADDLE_LOWER_BY``·|U|, or none is certified: a lower minimum than any found lies beside
    it, so returning the lowest certified one would not be the lowest minimum the solve can reach."""
    if not minimum_energies:
        return True
    low = min(minimum_energies)
    return saddle_energy < low - SADDLE_LOWER_BY * abs(low)


def budget_clock() -> float:
    """The clock of a solver's cost bound (``time_limit``, ``TIME_BUDGET``): the CPU seconds of the
    calling thread (``time.thread_time``), not wall seconds.  A bound on wall time made the rows depend
    on the machine's load: at load ≈ 20 on 2 cores fem's tension-field ci 0 solves ran out of their
    27 s budget and came back not converged, where they converge in ≈ 5 s alone (measured 2026-12-20).
    The thread's CPU time advances only while it runs, so a loaded machine stops a solve after the same
    work as an idle one; it never exceeds the wall time, so no solve that fits today is cut shorter.
    ``SolveMeta.wall_time`` stays wall time: it reports the cost, it decides nothing."""
    return time.thread_time()


@dataclass(frozen=True)
class Branch:
    """One distinct local minimum found from one start (wrinkled state: the branch study).

    ``label`` names the start ("threshold mode", "sine n=7", "random seed 3"); ``wavelength`` is λ at
    the centre (zero crossings of ζ(0, y) nearest y = 0, units of W); ``n_wrinkles`` the number of
    half-waves across the width at x = 0.
    """

    label: str
    energy: float
    wavelength: float
    n_wrinkles: int
    certified: bool
    n_negative: int


@dataclass(frozen=True)
class Solution:
    """A solver's answer to one scene at one resolution (frozen: the observables of every state read one
    solution, and none may change it for the next).

    Fields are exposed by sampling on the reference (undeformed) configuration:
      * ``sample_stress(x, y)`` → array (3, n): σ_xx, σ_yy, σ_xy in units of Y (thickness-integrated).
      * ``sample_displacement(x, y)`` → array (3, n): u_x, u_y, ζ in units of W.
    ``energy`` is the enthalpy U = E − Work in units of Y W² for load control, and the elastic energy E
    for displacement control.  ``realized_tension`` is the mean σ_xx over the clamp (units of Y).
    ``points`` (n, 2) and ``triangles`` (m, 3) describe the solver's own mesh (for figures).

    Typed facts the harness reads (``None`` where a state has none):
      * ``reference_planar_energy`` — U of the planar (Hookean) state on this solve's own mesh, so that
        a gain U_plane − U is a difference on one discretization (Eq. 7);
      * ``confinement(x)`` → Φ²(x), the transverse arclength wasted by wrinkles/folds measured directly
        (Eq. 9), for states whose ζ does not resolve the wrinkles (tension field);
      * ``certificate`` — the full-space minimum certificate (tension field, wrinkled);
      * ``branches`` — every distinct minimum the solve found from its starts (wrinkled);
      * ``h_across`` — the mesh spacing across the width at x = 0 (units of W), and
        ``rows_needed`` — the rows per wavelength this discretization needs for 1 % on λ, A and U
        (measured by the solver's own convergence test), counted per *full period* of ζ(0, y), i.e.
        2|y⁺ − y⁻|/h (the paper's λ = |y⁺ − y⁻| is half a period): below it a wrinkled solve is
        *under-resolved*.
    ``diagnostics`` holds free solver-specific numbers; the harness stores them as ``solver_<name>``
    columns, so they can never replace a harness observable.
    """

    scene: Scene
    resolution: Resolution
    meta: SolveMeta
    points: np.ndarray | None = None
    triangles: np.ndarray | None = None
    sample_stress: Callable[[np.ndarray, np.ndarray], np.ndarray] | None = None
    sample_displacement: Callable[[np.ndarray, np.ndarray], np.ndarray] | None = None
    energy: float | None = None
    realized_tension: float | None = None
    spectrum: Spectrum | None = None
    reference_planar_energy: float | None = None
    confinement: Callable[[np.ndarray], np.ndarray] | None = None
    certificate: MinimumCertificate | None = None
    branches: tuple[Branch, ...] = ()
    h_across: float | None = None
    rows_needed: float | None = None
    diagnostics: dict[str, float] = field(default_factory=dict)
    profiles: dict[str, tuple[np.ndarray, np.ndarray]] = field(default_factory=dict)


@runtime_checkable
class Solver(Protocol):
    """The whole contract between the harness and a solver.

    ``solve(scene, resolution)`` → Solution (raises ``NotSupported`` for a state not in ``states``).
    ``small_strain``: whether the kinematics are linear (else the cross-solver check uses the claim's
    small-strain limit).  ``ladder_shift[state]``: refinement levels this solver needs above a tier's
    ladder for that state to be in the asymptotic range (measured; 0 if absent).
    """

    name: str
    states: tuple[str, ...]
    small_strain: bool
    ladder_shift: Mapping[str, int]
    unavailable: str

    def solve(self, scene: Scene, resolution: Resolution) -> Solution: ...
