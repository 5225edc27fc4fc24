"""Optional accelerators: which are missing here, what that costs (measured), and what installs them.

A run says once, at its start, what it goes without (``start_note``); the report's Figures section says
why it is empty without matplotlib (``figures_missing``).  Nothing here is required: each solver falls
back by itself (SuperLU for CHOLMOD, ``solvers/fem/linalg.py``); this module only tells the user.

The costs are the measurements of the README and the benchmarks' RESULTS files:

- CHOLMOD (scikit-sparse) against SciPy's SuperLU: a tension-field refactorization at ci 0 takes 0.24 s
  against 1.15 s (README, "Sparse solver"); the README's test command on a fresh clone ran for over an
  hour on SuperLU, against 23.5 min with CHOLMOD and OpenBLAS (issue 22; README, "Tiers and what they cost").
- OpenBLAS under CHOLMOD against the reference BLAS that Debian's libsuitesparse links by default: one
  factorization of the fem wrinkled ci 0 Hessian 0.25 s against 0.59 s, and the ci claims' fem wrinkled
  solves 664 s against 1059 s (benchmarks/RESULTS_wrinkled_fem.md, section 9).
"""

from __future__ import annotations

import importlib.util
import sys
from dataclasses import dataclass

__all__ = ["Missing", "INSTALL", "has_cholmod", "cholmod_blas", "has_matplotlib", "missing", "start_note",
           "figures_missing"]

#: The one command that installs every accelerator it can (and says what it skipped).
INSTALL = ".ci/setup"


@dataclass(frozen=True)
class Missing:
    """One accelerator this machine lacks: what it is, what going without it costs, what installs it."""

    name: str
    cost: str
    install: str

    def line(self) -> str:
        return f"note: no {self.name}: {self.cost}; install: {self.install}"


def has_cholmod() -> bool:
    """Whether scikit-sparse's CHOLMOD imports (without it the solvers factor with SuperLU)."""
    try:
        import sksparse.cholmod  # noqa: F401 — optional dependency, only probed
    except ImportError:
        return False
    return True


def cholmod_blas() -> str | None:
    """The BLAS that CHOLMOD runs on here: "openblas" (or another optimized one), "reference" (netlib),
    or None when it cannot be told (no CHOLMOD, or no /proc/self/maps: not Linux).

    Read from the shared objects mapped into this process once CHOLMOD is loaded, as
    ``benchmarks/bench_cholmod_blas.py`` does; NumPy's and SciPy's own bundled BLAS (under
    site-packages) are not CHOLMOD's and are left out."""
    if not has_cholmod():
        return None
    try:
        with open("/proc/self/maps") as fh:
            paths = {line.split()[-1] for line in fh if "blas" in line.lower()}
    except OSError:
        return None
    system = [p for p in paths if p.startswith("/") and "site-packages" not in p]
    # libcholmod calls libblas.so.3: Debian's netlib one lives in .../blas/, OpenBLAS's in .../openblas-*/
    libblas = [p for p in system if p.rsplit("/", 1)[-1].startswith("libblas.so")]
    if libblas:
        return "reference" if any("/blas/libblas.so" in p for p in libblas) else "openblas"
    if any(k in p.lower() for p in system for k in ("openblas", "mkl", "blis")):
        return "openblas"
    return None


def has_matplotlib() -> bool:
    """Whether matplotlib (the optional extra ``figures``) can be imported."""
    if "matplotlib" in sys.modules:
        return sys.modules["matplotlib"] is not None
    return importlib.util.find_spec("matplotlib") is not None


CHOLMOD = Missing(
    "CHOLMOD (scikit-sparse)",
    "the sparse solves fall back to SciPy's SuperLU, about 5× slower per factorization (a tension-field "
    "refactorization at ci 0: 1.15 s against 0.24 s, README \"Sparse solver\"); the README's test "
    "command took over an hour on SuperLU against 23.5 min (issue 22; README, \"Tiers and what they cost\")",
    f"{INSTALL}  (or: apt-get install libsuitesparse-dev && pip install scikit-sparse==0.4.16)")
OPENBLAS = Missing(
    "OpenBLAS under CHOLMOD",
    "CHOLMOD runs on the reference BLAS: a fem wrinkled ci 0 factorization takes 0.59 s against 0.25 s, "
    "the ci claims' fem wrinkled solves 1059 s against 664 s (benchmarks/RESULTS_wrinkled_fem.md, §9)",
    f"{INSTALL}  (or: apt-get install libopenblas0-pthread)")
MATPLOTLIB = Missing(
    "matplotlib",
    "the report is written without its figures and fit plots (its Figures section says so)",
    'pip install -e ".[figures]"')


def missing(figures: bool = True) -> list[Missing]:
    """The accelerators this machine lacks (matplotlib only when ``figures``: a command that draws)."""
    out = []
    if not has_cholmod():
        out.append(CHOLMOD)
    elif cholmod_blas() == "reference":
        out.append(OPENBLAS)
    if figures and not has_matplotlib():
        out.append(MATPLOTLIB)
    return out


def start_note(figures: bool = True) -> str:
    """What a run prints once at its start: one line per missing accelerator ("" when none)."""
    return "\n".join(m.line() for m in missing(figures))


def figures_missing() -> str:
    """Why the report has no figures when matplotlib is missing ("" when it is installed)."""
    if has_matplotlib():
        return ""
    return (f"figures not drawn: matplotlib is not installed (the optional extra `figures`: "
            f"{MATPLOTLIB.install}); the tables above hold every number the figures would show")
