"""Planning: which (solver, scene, resolution) jobs a set of claims needs, and on which ladder.

Every claim is solved on the tier's resolution ladder ``LADDER`` (levels −2, −1, 0: mesh densities
ρ₀/16, ρ₀/4, ρ₀ of the tier), shifted up for a solver whose ``ladder_shift`` asks for it — one shift
per claim (``resolution_for``), so a claim comparing two states compares them on one mesh.  A claim's
``reference`` state is solved on the same scenes with the state replaced (``reference_scenes``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Iterable

from repro.claims import Claim, scenes_of
from repro.results import row_key
from repro.scenes import SCENE_SETS
from repro.states import reference_scene, solve_order
from solvers import get_solver
from solvers.api import Resolution, Scene

__all__ = ["LADDER", "SMALL_STRAIN_FACTOR", "Job", "resolution_for", "ladder_text", "claim_scenes",
           "reference_scenes", "jobs_for", "cheap_first"]

LADDER = (-2, -1, 0)

#: T̃ of the small-strain twin scenes is the claim's T̃ times this factor (``repro.agreement``).
SMALL_STRAIN_FACTOR = 1e-4


@dataclass(frozen=True)
class Job:
    solver: str
    scene: Scene
    resolution: Resolution

    def key(self, version: str) -> str:
        """Key of the job's observation row (``version``: ``repro.versions.code_version``)."""
        return row_key(self.solver, self.scene.key(), self.resolution.key(), version)

    def solve_key(self, solver_version: str) -> str:
        """Key of the job's stored solution (``version``: ``repro.versions.solver_version``)."""
        return row_key(self.solver, self.scene.key(), self.resolution.key(), f"s{solver_version}")

    def label(self) -> str:
        sc = self.scene
        return (f"{self.solver:5s} {sc.state:13s} L={sc.L:g} nu={sc.nu:g} T={sc.T:g}"
                + (f" eps={sc.eps:.3g}" if sc.eps else "")
                + (f" start={sc.start}" if sc.start != "default" else "") + f" [{self.resolution.key()}]")


def resolution_for(solver: str, c: Claim, tier: str, level: int) -> Resolution:
    """The resolution a ladder level means for this solver and claim: its ``ladder_shift`` for the
    state of the claim's own scenes, applied to *every* scene of the claim (its reference state too).

    NOTE: one shift per claim, not per scene: a claim that compares two states (U_TFT against U_plane,
    x*_TFT / x*_plane) must compare them on the same mesh.  It is the shift of the state the claim is
    about: for every claim of the registry before the wrinkled state this equals the largest shift of
    its states (buckling ≥ planar, tension field ≥ planar); a wrinkled claim measured against the
    tension field runs on the wrinkled ladder, whose cost bounds the ci tier (README, "Tiers").
    """
    shifts = get_solver(solver).ladder_shift
    return Resolution(tier, level + shifts.get(SCENE_SETS[c.scenes].state, 0))


def ladder_text(solver: str, c: Claim, tier: str) -> str:
    """The ladder's levels for this solver and claim, e.g. "−1/0/+1 of ci" (each ×4 triangles)."""
    return "/".join(f"{resolution_for(solver, c, tier, lv).level:+d}" for lv in LADDER) + f" of {tier}"


def _scaled(scenes: tuple[Scene, ...], scale_T: float) -> tuple[Scene, ...]:
    return scenes if scale_T == 1.0 else tuple(sc.replace(T=sc.T * scale_T) for sc in scenes)


def claim_scenes(c: Claim, tier: str, scale_T: float = 1.0, whole: bool = False) -> tuple[Scene, ...]:
    """The claim's scenes on ``tier``, T̃ scaled by ``scale_T`` (1: as registered); restricted to the
    claim's ``subset``/``point`` unless ``whole`` (the solves cover the whole set, for figures)."""
    scenes = SCENE_SETS[c.scenes].scenes(tier) if whole else scenes_of(c, tier)
    return _scaled(scenes, scale_T)


def reference_scenes(c: Claim, tier: str, scale_T: float = 1.0, whole: bool = False) -> tuple[Scene, ...]:
    """The claim's scenes in its ``reference`` state (the same physics otherwise, the default start and
    the state's ``StateSpec.as_reference``: ε = 0 for the planar and tension-field states)."""
    if not c.reference:
        return ()
    scenes = claim_scenes(c, tier, scale_T, whole)
    return tuple(dict.fromkeys(reference_scene(sc, c.reference) for sc in scenes))


def jobs_for(claims: Iterable[Claim], solvers: Iterable[str], tier: str, scale_T: float = 1.0) -> list[Job]:
    """All (solver, scene, resolution) a set of claims needs, cheap first."""
    jobs: dict[Job, None] = {}  # a Job is its (solver, scene, resolution): insertion order, no repeats
    for name in solvers:
        states = get_solver(name).states
        for c in claims:
            if name not in c.solvers or not set(c.needs) <= set(states):
                continue
            sets = [claim_scenes(c, tier, scale_T, whole=True),
                    reference_scenes(c, tier, scale_T, whole=True)]
            for scenes in sets:
                for level in LADDER:
                    for sc in scenes:
                        jobs.setdefault(Job(name, sc, resolution_for(name, c, tier, level)))
    return cheap_first(jobs)


def cheap_first(jobs: Iterable[Job]) -> list[Job]:
    """``jobs`` coarse levels first, within a level by the state's ``StateSpec.solve_order`` (the planar
    state first); otherwise in the order given."""
    return sorted(jobs, key=lambda j: (j.resolution.level, solve_order(j.scene)))
