"""Determinism: the same scene, resolution, seed and code version give the same numbers, per solver."""

import numpy as np
import pytest

from repro.states import observe
from solvers import SOLVER_NAMES, get_solver
from solvers.api import Resolution, Scene


@pytest.mark.parametrize("solver", SOLVER_NAMES)
@pytest.mark.parametrize("state", ["planar", "buckling", "tension_field"])
def test_same_inputs_same_numbers(solver, state):
    s = get_solver(solver)
    if state not in s.states:
        pytest.skip(f"{solver} does not run {state} here: {s.unavailable or 'not implemented'}")
    scene, res = Scene(state=state, seed=3), Resolution("ci", -2)
    runs = []
    for other in (None, scene.replace(T=2 * scene.T)):
        if other is not None:  # a solve in between: a result must not depend on what came before
            s.solve(other, res)
        runs.append(observe(s.solve(scene, res))[0])
    a, b = runs
    assert a.keys() == b.keys()
    for k in a:
        assert np.array_equal(np.asarray(a[k]), np.asarray(b[k]), equal_nan=True), k
