"""Escape from a symmetric saddle (ci default scene, ε = 6e-8, ci −1): the y-odd class minimum has one
negative full-space eigenvalue; ``escape_class`` minimizes in the half space from it and the result is
certified in the full space.

    python benchmarks/bench_wrinkled_fem_escape.py
"""
import time

from solvers.api import Resolution, Scene
from solvers.fem import wrinkled as w
from solvers.fem.wrinkled import field as wf

sc = Scene(state="wrinkled", eps=6e-8, start="default")
m = w.wrinkle_nodes(8, Resolution("ci", -1))
t = time.time()
odd = w.solve_class(sc, [m], -1)
even = w.solve_class(sc, [m], 1)
print("classes", time.time() - t, odd.energy, even.energy)
for cs in (odd, even):
    c, _ = w.certify_full_space(sc, *m, cs.raw, cs.result, "x")
    print(cs.label, c.n_negative, c.certified)
t = time.time()
e = w.certificate.escape_class(sc, m, odd, even)
print("escape", time.time() - t, e.result.message, e.result.iterations, e.energy)
c, _ = w.certify_full_space(sc, *m, e.raw, e.result, "half")
print(c)
f = wf.WrinkledField(*m, e.raw, .4)
print(wf.wrinkle_count(*f.center_profile()))
