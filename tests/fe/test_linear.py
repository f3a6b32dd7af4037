"""The direct solvers behind the Newton systems: a solve with the factors, with PARDISO's
iterative refinement (``solve``) and without it (``apply``, the GMRES preconditioner's), solves
the constrained mixed P2/P1 tangent to round-off."""

import numpy as np
import pytest
import scipy.sparse as sp

from cardiocal.fe import Fixed, NeoHookean, RigidMotion
from cardiocal.fe.linear import PardisoFactorisation, SuperLUFactorisation, full_matrix
from cardiocal.fe.solver import Problem


def constrained_tube_tangent(tube_mesh) -> sp.csr_matrix:
    """Upper triangle of the Newton matrix of the twisted, stretched tube, Dirichlet rows
    cleared."""
    top = RigidMotion(
        "top",
        (0.0, 0.0, 30.0),
        (0.0, 0.0, 1.0),
        theta_rad=lambda t: t * np.deg2rad(20.0),
        w_mm=lambda t: 6.0 * t,
    )
    problem = Problem(tube_mesh, NeoHookean(10.0), [Fixed("bottom"), top])
    state = problem.reference_state()
    state[problem.dirichlet_dofs] = problem.dirichlet_values(0.5)
    _, data, _, _ = problem.residual_and_tangent(state, 0.5)
    data[problem._clear] = 0.0
    data[problem._unit] = 1.0
    return problem.space.matrix(data)


@pytest.mark.parametrize("factorisation", [PardisoFactorisation, SuperLUFactorisation])
@pytest.mark.parametrize("with_skew", [False, True])
def test_solve_and_unrefined_apply_both_solve_the_mixed_tangent(
    tube_mesh, factorisation, with_skew
):
    upper = constrained_tube_tangent(tube_mesh)
    n = upper.shape[0]
    skew = None
    if (
        with_skew
    ):  # a follower-pressure-like skew part makes the system unsymmetric (PARDISO type 11)
        block = sp.random(n, n, density=1e-4, random_state=np.random.default_rng(5)).tocsr()
        skew = 1e-3 * abs(upper).max() * (block - block.T).tocsr()
    matrix = full_matrix(upper) if skew is None else full_matrix(upper) + skew
    rhs = np.random.default_rng(7).standard_normal(n)
    direct = factorisation()
    direct.factorise(upper, skew)
    for solution in (direct.solve(rhs), direct.apply(rhs)):
        assert np.linalg.norm(matrix @ solution - rhs) <= 1e-10 * np.linalg.norm(rhs)
    direct.close()
