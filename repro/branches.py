"""The branch study of the wrinkled state: which minima the starts reach, and which one the claims use.

Wrinkle-number selection is path dependent (Part II, §V; issues 10–11): the same scene has several
local minima with different λ.  For the default wrinkled scene at each ε of the tier's ε sweep
(``wrinkle_eps_sweep``), each solver solves from the starts of ``branch_starts`` — its default path
(what the claims use), the threshold mode, sinusoids with k − 1, k, k + 1 periods across the width (k
from the default solution's λ: k = round(1/(2λ))), and a seeded random field — on the ladder's level
``BRANCH_LEVEL`` (plus the solver's ``ladder_shift``), and every solve is stored like any other
observation (``Scene.start`` tells them apart).  ``studies.branch_summary`` then says, per solver and
ε, how many distinct minima were found, whether the default path reached the lowest-energy one, and
the spread of λ among the minima whose energies differ by less than the energy's discretization error.
"""

from __future__ import annotations

import math
from typing import Iterable

from repro.claims import Claim
from repro.plan import Job, claim_scenes
from repro.results import Store
from repro.scenes import SCENE_SETS
from solvers import SOLVER_NAMES, get_solver
from solvers.api import Resolution, Scene

__all__ = ["BRANCH_LEVEL", "BRANCH_SCENES", "branch_starts", "default_jobs", "start_jobs",
           "uses_branch_study", "wrinkled_solvers"]

#: Ladder level of the study (the middle of −2, −1, 0): six solves per ε and solver must stay cheap.
BRANCH_LEVEL = -1
#: The scene set whose scenes are studied (each with every start).
BRANCH_SCENES = "wrinkle_eps_sweep"


def branch_starts(k: int) -> tuple[str, ...]:
    """The starts besides the default path: the threshold mode, sinusoids with k − 1, k, k + 1 full
    periods across the width (those ≥ 1), and a seeded random field."""
    return ("threshold", *(f"sine{j}" for j in (k - 1, k, k + 1) if j >= 1), "random")


def wrinkled_solvers(solvers: Iterable[str]) -> list[str]:
    """The solvers among ``solvers`` that have the wrinkled state (those the study runs)."""
    return [s for s in solvers if "wrinkled" in get_solver(s).states]


def default_jobs(tier: str, solvers: Iterable[str] = SOLVER_NAMES) -> list[Job]:
    """The default-path solves of the study (the claims' own scenes, at the study's level)."""
    out = []
    for s in wrinkled_solvers(solvers):
        res = Resolution(tier, BRANCH_LEVEL + get_solver(s).ladder_shift.get("wrinkled", 0))
        out += [Job(s, sc, res) for sc in SCENE_SETS[BRANCH_SCENES].scenes(tier)]
    return out


def _periods(row: dict | None) -> int | None:
    """k = round(1/(2λ)): full periods across the width of a stored default solve (None: no λ)."""
    lam = float(row.get("wrinkle_wavelength", math.nan)) if row else math.nan
    return max(1, round(1.0 / (2.0 * lam))) if math.isfinite(lam) and lam > 0 else None


def start_jobs(store: Store, defaults: list[Job], version: dict[str, str]) -> list[Job]:
    """The other starts of each default job whose row is stored with a λ (k from that λ); a default
    solve without a λ (failed, or no wrinkles) gets the threshold and random starts only."""
    out = []
    for j in defaults:
        k = _periods(store.get(j.key(version[j.solver])))
        starts = branch_starts(k) if k else ("threshold", "random")
        out += [Job(j.solver, j.scene.replace(start=st), j.resolution) for st in starts]
    return out


def uses_branch_study(c: Claim, tier: str) -> bool:
    """Whether claim ``c``'s verdict reads the study (``repro.evaluate``): a wrinkled claim with a scene
    of the study among its own (at the claim's T̃)."""
    return "wrinkled" in c.needs and bool(set(claim_scenes(c, tier)) & set(study_scenes(tier)))


def study_scenes(tier: str) -> tuple[Scene, ...]:
    """The scenes of the study (default start) on ``tier``."""
    return SCENE_SETS[BRANCH_SCENES].scenes(tier)
