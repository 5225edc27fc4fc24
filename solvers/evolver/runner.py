"""Drive the ``evolver`` binary: datafile + command script in a scratch folder, subprocess with a timeout.

The command script runs non-interactively (``evolver -x -f script datafile``: ``-x`` exits on the first
error; the script ends with ``quit``), prints tagged lines (``ITER``, ``RESULT``, ``EIG``) and writes the
vertex coordinates to a file, which :func:`run_evolver` parses.  Nothing is kept between runs.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import tempfile
import time
from dataclasses import dataclass, field

import numpy as np

from solvers.api import NotSupported

__all__ = ["EVOLVER", "EVOLVER_LD", "EvolverRun", "evolver_path", "grip_pdelta", "require_evolver",
           "run_evolver"]

#: Name of the Surface Evolver binary looked up on PATH (Debian package ``evolver-nox``).
EVOLVER = "evolver"
#: The long-double build of the same package, used when present (planar state).  NOTE: SE differentiates
#: the energy with respect to an ``optimizing_parameter`` (the load-control grip) by central differences
#: with step ``pdelta``; the error is erratic in pdelta, not a clean power law.  Measured (ci 0, clamped,
#: load control; recomputed ‖∇U‖/clamp force): double build, pdelta 1e-7 → 1e-9, 3e-8 → 4e-10, 1e-8 →
#: 1.2e-9 at T̃ = 0.01, and ∝ 1/h² finer (1.6e-9 at ci +2 for 3e-8); long-double build, pdelta = 3e-10:
#: ≤ 3.5e-10 over ci −2 … +1 and T̃ = 1e-6 … 0.1, 1.4e-9 at ci +2 and T̃ = 1e-6 (the small-strain twin of
#: T̃ = 0.01); pdelta ≤ 1e-12 does not move the grip at all.  Planar runs use the long-double build (its
#: cost is ≈ 1.3× the double's), the tension field the double build (rtol 1e-8 there).
EVOLVER_LD = "evolver-nox-ld"


def evolver_path(precision: str = "long") -> str | None:
    """Absolute path of the binary to run, None without ``evolver`` on PATH.

    ``precision="long"``: ``evolver-nox-ld`` if on PATH, else ``evolver``; ``"double"``: ``evolver``.
    """
    if shutil.which(EVOLVER) is None:
        return None
    if precision == "long":
        return shutil.which(EVOLVER_LD) or shutil.which(EVOLVER)
    return shutil.which(EVOLVER)


def grip_pdelta(precision: str = "long") -> float:
    """Finite-difference step of the grip parameter for the binary in use (best measured, see EVOLVER_LD)."""
    path = evolver_path(precision) or ""
    return 3e-10 if os.path.basename(path) == EVOLVER_LD else 3e-8


def require_evolver(precision: str = "long") -> str:
    """The binary's path; raises ``api.NotSupported("evolver not on PATH")`` without it."""
    path = evolver_path(precision)
    if path is None:
        raise NotSupported("evolver not on PATH")
    return path


@dataclass
class EvolverRun:
    """What one run produced: tagged output lines, vertex displacements (n, 3) (the ``{VERTS}`` file),
    wall time, stdout tail."""

    lines: dict[str, list[list[str]]]
    displacements: np.ndarray | None
    wall_time: float
    returncode: int
    timed_out: bool
    stdout_tail: str = ""
    extra: dict = field(default_factory=dict)

    def last(self, tag: str) -> list[str] | None:
        rows = self.lines.get(tag, [])
        return rows[-1] if rows else None


def run_evolver(datafile: str, script: str, n_vertices: int, timeout: float,
                tags: tuple[str, ...] = ("ITER", "RESULT", "EIG", "PHASE"), precision: str = "long"
                ) -> EvolverRun:
    """Run SE on ``datafile`` with the command ``script``; the script must write the vertices
    (``id u_x u_y ζ`` per line) to the file named by the placeholder ``{VERTS}``.

    Returns an :class:`EvolverRun` (``extra["cpu_time"]``: the child's user + system CPU seconds, which
    on a shared machine says more than the wall time); a timeout or a non-zero exit is reported there,
    never raised.
    """
    import resource

    exe = require_evolver(precision)
    with tempfile.TemporaryDirectory(prefix="se_") as tmp:
        fe, cmd, verts = (os.path.join(tmp, f) for f in ("sheet.fe", "run.cmd", "verts.txt"))
        with open(fe, "w") as f:
            f.write(datafile)
        with open(cmd, "w") as f:
            f.write(script.replace("{VERTS}", verts))
        env = dict(os.environ, EVOLVERPATH=tmp + ":::")  # no search of the doc/example folders
        t0 = time.perf_counter()
        r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
        timed_out = False
        try:
            proc = subprocess.run([exe, "-x", "-i", "-f", cmd, fe], capture_output=True, text=True,
                                  check=False, timeout=timeout, cwd=tmp, env=env, stdin=subprocess.DEVNULL)
            out, rc = proc.stdout + proc.stderr, proc.returncode
        except subprocess.TimeoutExpired as e:
            timed_out = True
            out = (e.stdout.decode() if isinstance(e.stdout, bytes) else (e.stdout or "")) + \
                  (e.stderr.decode() if isinstance(e.stderr, bytes) else (e.stderr or ""))
            rc = -9
        wall = time.perf_counter() - t0
        r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
        cpu = (r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime)
        lines: dict[str, list[list[str]]] = {t: [] for t in tags}
        for ln in out.splitlines():
            parts = ln.split()
            if parts and parts[0] in lines:
                lines[parts[0]].append(parts[1:])
        disp = None
        if os.path.exists(verts) and n_vertices > 0:
            raw = np.loadtxt(verts, ndmin=2)
            if raw.shape[0] == n_vertices:
                disp = np.empty((n_vertices, 3))
                disp[raw[:, 0].astype(np.int64) - 1] = raw[:, 1:4]
    return EvolverRun(lines, disp, wall, rc, timed_out, out[-4000:],
                      {"cpu_time": cpu, "binary": os.path.basename(exe)})
