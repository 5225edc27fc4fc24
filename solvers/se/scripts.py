"""Surface Evolver command scripts (the SE command language; one statement per line, loops on one line).

NOTE (SE 2.70, checked): ``hessian_normal`` is ON by default and restricts Hessian moves to the surface
normal — for a flat sheet that is ζ only, so a planar Newton step cannot move a vertex in-plane (measured:
the ci −2 planar sheet stays at U = −9.7e-6 instead of −3.93e-4, and SE's projected vertex forces then
read 0).  Every script turns it off first.  Single letters are SE commands (``k``, ``g``, ``r``, …): loop
variables have longer names.
"""

from __future__ import annotations

__all__ = ["PRELUDE", "newton_loop", "dump_vertices", "result_line"]

#: Toggles every run needs: in-plane Hessian moves; no interactive pauses.
PRELUDE = "hessian_normal off\n"


def newton_loop(max_iter: int, rel_tol: float, tag: str = "ITER", min_iter: int = 2) -> str:
    """Plain ``hessian`` (Newton) steps until |ΔU| ≤ rel_tol·|U| (after ``min_iter`` steps).

    Prints ``ITER k U ΔU grip`` after each step; leaves ``itn`` (steps done) and ``de`` (last ΔU).
    """
    return (
        f"for ( itn := 1 ; itn <= {max_iter} ; itn++ ) {{ e0 := total_energy; hessian; de := e0 - total_energy; "
        f'printf "{tag} %d %.17g %.17g %.17g\\n", itn, total_energy, de, grip; '
        f"if itn >= {min_iter} and abs(de) <= {rel_tol!r}*abs(total_energy) then break; }};\n"
    )


def result_line(tag: str = "RESULT") -> str:
    """``RESULT U grip max|v_force|`` — SE's own energy, grip and largest projected vertex force."""
    return ("recalc\n"
            f'printf "{tag} %.17g %.17g %.17g\\n", total_energy, grip, '
            "max(vertex, sqrt(v_force[1]^2+v_force[2]^2+v_force[3]^2))\n")


def dump_vertices() -> str:
    """Write ``id u_x u_y ζ`` (x − xref, y − yref, z) of every vertex to the runner's ``{VERTS}`` file.

    NOTE: the displacement, not the position, is printed: formed in SE's own precision (long double in
    the ``-ld`` build) and printed to 17 digits it keeps T̃ = 1e-6 strains exact; positions printed to 17
    digits would carry 1e-16 · L̃ absolute error, 1e-9 relative in the gradient at T̃ = 1e-6.
    """
    return ('foreach vertex vv do printf "%d %.17g %.17g %.17g\\n", vv.id, vv.x - vv.xref, vv.y - vv.yref, '
            'vv.z >> "{VERTS}"\n')
