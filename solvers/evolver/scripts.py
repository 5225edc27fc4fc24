"""Surface Evolver command scripts (the SE command language; one statement per line, loops on one line).

NOTE (SE 2.70, checked): ``hessian_normal`` is ON by default and restricts Hessian moves to the surface
normal — for a flat sheet that is ζ only, so a planar Newton step cannot move a vertex in-plane (measured:
the ci −2 planar sheet stays at U = −9.7e-6 instead of −3.93e-4, and SE's projected vertex forces then
read 0).  Every script turns it off first.  Single letters are SE commands (``k``, ``g``, ``r``, …): loop
variables have longer names.
"""

from __future__ import annotations

__all__ = ["FORM_FACTORS", "PRELUDE", "dump_vertices", "newton_loop", "result_line"]

#: The form factors {s11, s12, s22} of every facet, computed by SE from the reference coordinates xref, yref
#: of its vertices in SE's own order (facet vertex k = tail of its k-th edge).  NOTE: SE reads the
#: datafile's numbers as doubles, so form factors written there carry ≈ 1e-16 relative rounding against
#: the Gram matrix of the (exact, double) reference coordinates: a prestrain of 1e-16 that left the
#: sliding strip at T̃ = 1e-6 with a gradient of 1.25e-9 of the clamp force; computed here in SE's
#: precision from the same coordinates it is 2.5e-12 (tests/solvers/evolver/test_pitfalls.py).
FORM_FACTORS = (
    "foreach facet ff do { "
    "set ff.form_factors[1] (ff.vertex[2].xref - ff.vertex[1].xref)^2"
    " + (ff.vertex[2].yref - ff.vertex[1].yref)^2; "
    "set ff.form_factors[2] (ff.vertex[2].xref - ff.vertex[1].xref)*(ff.vertex[3].xref - ff.vertex[1].xref)"
    " + (ff.vertex[2].yref - ff.vertex[1].yref)*(ff.vertex[3].yref - ff.vertex[1].yref); "
    "set ff.form_factors[3] (ff.vertex[3].xref - ff.vertex[1].xref)^2"
    " + (ff.vertex[3].yref - ff.vertex[1].yref)^2; }\n"
    "recalc\n"
)

#: What every run does first: in-plane Hessian moves; the reference form factors in SE's precision.
PRELUDE = "hessian_normal off\n" + FORM_FACTORS


def newton_loop(max_iter: int, rel_tol: float, tag: str = "ITER", min_iter: int = 2) -> str:
    """Plain ``hessian`` (Newton) steps until |ΔU| ≤ rel_tol·|U| and |Δgrip| ≤ rel_tol·|grip| (after
    ``min_iter`` steps).

    NOTE: the grip's derivatives are SE's finite differences, so it converges linearly while U is flat
    in it (ΔU ~ k δa²): stopping on ΔU alone left the grip off by up to 5e-7 of the clamp force (ci 0,
    T̃ = 1e-4); hence the grip test.  Prints ``ITER k U ΔU grip``; leaves ``itn`` and ``de``.
    """
    return (
        f"for ( itn := 1 ; itn <= {max_iter} ; itn++ ) {{ e0 := total_energy; gripold := grip; hessian; "
        "de := e0 - total_energy; dgrip := grip - gripold; "
        f'printf "{tag} %d %.17g %.17g %.17g %.17g\\n", itn, total_energy, de, grip, dgrip; '
        f"if itn >= {min_iter} and abs(de) <= {rel_tol!r}*abs(total_energy) "
        f"and abs(dgrip) <= {rel_tol!r}*abs(grip) "
        "then break; };\n"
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
