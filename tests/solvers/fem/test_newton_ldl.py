"""Modified-LDLᵀ Newton (``solvers.fem.newton_ldl``): the modified solve and the curvature direction on
known matrices, a known non-convex answer, one factorization per step, and the same fem wrinkled minimum
as the shifted Newton."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp

pytest.importorskip("sksparse.cholmod")

from solvers.fem import newton_ldl as NL  # noqa: E402
from solvers.fem import wrinkled as wr  # noqa: E402
from solvers.fem.eigen import inertia  # noqa: E402

from .test_wrinkled import MESH, SCENE  # noqa: E402


def sparse_symmetric(n: int, shift: float, seed: int) -> sp.csc_matrix:
    """A random sparse symmetric matrix with a dominant diagonal, shifted by −shift (indefinite if > 0)."""
    rng = np.random.default_rng(seed)
    A = sp.random(n, n, density=0.05, random_state=rng)
    A = A + A.T + sp.diags(rng.uniform(1.0, 3.0, n) + 2.0 * abs(A).sum(axis=1).A.ravel() - shift)
    return sp.csc_matrix(A)


def test_modified_solve_is_the_exact_solve_on_a_positive_definite_matrix() -> None:
    A = sparse_symmetric(60, 0.0, 1)
    F = NL.LDLFactor().factor(A)
    D = F.D()
    assert np.all(D > 0)
    b = np.random.default_rng(2).standard_normal(60)
    assert np.allclose(A @ NL.modified_solve(F, D, b), b, rtol=0, atol=1e-10)


@pytest.mark.parametrize("seed", [3, 4, 5])
def test_pivot_signs_count_the_negative_eigenvalues_and_give_a_negative_curvature(seed: int) -> None:
    """Sylvester: #{D_k < 0} = #{eigenvalues < 0}; v of the most negative pivot has vᵀAv = θ < 0; the
    modified step is a descent direction (bᵀ M⁻¹ b > 0 for the positive definite M = L D̃ Lᵀ)."""
    A = sparse_symmetric(80, 6.0, seed)
    F = NL.LDLFactor().factor(A)
    D = F.D()
    n_neg = int((D < 0).sum())
    assert n_neg == inertia(A)[0] > 0
    v, theta = NL.curvature_direction(F, D)
    assert np.linalg.norm(v) == pytest.approx(1.0)
    assert theta < 0 and float(v @ (A @ v)) == pytest.approx(theta, rel=1e-10)
    b = np.random.default_rng(seed).standard_normal(80)
    assert float(b @ NL.modified_solve(F, D, b)) > 0


class DoubleWell:
    """U = (q0² − 1)² + q1² (minima (±1, 0), U = 0; a saddle at 0), as ``newton.Energy``."""

    def enthalpy(self, q: np.ndarray) -> float:
        return float((q[0] ** 2 - 1.0) ** 2 + q[1] ** 2)

    def gradient(self, q: np.ndarray) -> np.ndarray:
        return np.array([4.0 * q[0] * (q[0] ** 2 - 1.0), 2.0 * q[1]])

    def hessian(self, q: np.ndarray) -> sp.csr_matrix:
        return sp.csr_matrix(np.diag([12.0 * q[0] ** 2 - 4.0, 2.0]))


@pytest.mark.parametrize("nc", [False, True])
def test_leaves_the_concave_region_and_converges_with_one_factorization_per_step(nc: bool) -> None:
    res = NL.minimize_ldl(DoubleWell(), np.array([0.05, 0.5]), np.ones(2), energy_scale=1.0, rtol=1e-10,
                          negative_curvature=nc)
    assert res.converged, res.message
    assert abs(abs(res.q[0]) - 1.0) < 1e-8 and abs(res.q[1]) < 1e-8
    assert res.factorizations == res.iterations + 1 and res.failed_factorizations == 0
    assert res.history[0]["negative"] == 1  # it started where the Hessian is indefinite


def test_reaches_the_shifted_newton_minimum_from_its_basin() -> None:
    """From the shifted-Newton minimum of the fem wrinkled class of test_wrinkled (y-even), perturbed by
    1e-6 relative, the LDLᵀ Newton returns to it (U to 1e-13, ζ to 1e-6 of its size), one factorization
    per step.  NOTE: from the scene's own start the two methods may end in different near-degenerate
    minima (their non-convex paths differ; measured on this scene: U −3.97845e-4 against −3.97847e-4)."""
    a = wr.solve_class(SCENE, MESH, 1)
    assert a.result.converged
    p = a.problem
    q0 = a.result.q * (1.0 + 1e-6 * np.random.default_rng(5).standard_normal(p.n))
    res = NL.minimize_ldl(p, q0, 1.0 / np.sqrt(p.reference_diagonal()), energy_scale=wr.energy_scale(SCENE))
    assert res.converged, res.message
    assert res.energy == pytest.approx(a.energy, rel=1e-13)
    z = p.slices["zeta"]
    assert np.abs(res.q[z] - a.result.q[z]).max() <= 1e-6 * np.abs(a.result.q[z]).max()
    assert res.factorizations == res.iterations + 1 and res.failed_factorizations == 0
