"""Follower pressure: consistent tangent for a conservative load, exact homogeneous solution."""

import numpy as np
import pytest

from cardiocal.fe import Fixed, NeoHookean, Pressure, reaction, solve_quasistatic
from cardiocal.fe.solver import Problem


def test_pressure_tangent_is_consistent_when_the_rim_is_held(tube_mesh):
    """Inner surface pressurised, both ends clamped: the load is conservative, K_ff = dR_f/du_f."""
    problem = Problem(
        tube_mesh, NeoHookean(10.0), [Fixed("bottom"), Fixed("top"), Pressure("inner", 3.0)]
    )
    space = problem.space
    rng = np.random.default_rng(3)
    x = problem.reference_state()
    x[: space.n_u] += 0.05 * rng.standard_normal(space.n_u) * problem.free[: space.n_u]
    residual, data, _, skew = problem.residual_and_tangent(x, 1.0)
    K = space.matrix(data)
    dx = 1e-6 * rng.standard_normal(space.n) * problem.free
    plus = problem.residual_and_tangent(x + dx, 1.0, tangent=False)[0]
    minus = problem.residual_and_tangent(x - dx, 1.0, tangent=False)[0]
    product = K @ dx + K.T @ dx - K.diagonal() * dx + skew @ dx
    free = problem.free
    # conservative load: the assembled load stiffness is symmetric on the free dofs
    assert abs(skew[free][:, free]).max() < 1e-10 * abs(K).max()
    np.testing.assert_allclose(
        product[free], ((plus - minus) / 2)[free], rtol=0, atol=1e-7 * np.abs(product[free]).max()
    )


def test_suction_on_the_end_face_gives_the_exact_uniaxial_stretch(beam_mesh):
    """Traction -p n on the deformed face: sigma_xx = -p = mu (l^2 - 1/l) (a dead load would
    differ)."""
    mu, suction = 10.0, -8.0
    bcs = [
        Fixed("xmin", (0,)),
        Fixed("ymin", (1,)),
        Fixed("zmin", (2,)),
        Pressure("xmax", lambda t: t * suction),
    ]
    solution = solve_quasistatic(beam_mesh, NeoHookean(mu), bcs, [0.25, 0.5, 0.75, 1.0])
    from scipy.optimize import brentq

    stretch = brentq(lambda s: mu * (s**2 - 1 / s) + suction, 1.0, 3.0)
    X = solution.space.nodes_mm
    exact = np.vstack(
        [(stretch - 1) * X[0], (stretch**-0.5 - 1) * X[1], (stretch**-0.5 - 1) * X[2]]
    ).T
    np.testing.assert_allclose(solution.displacement_mm[-1], exact, atol=1e-8)
    # the symmetry face carries the pulled force: sigma_xx times the deformed area A0 / stretch
    force, _ = reaction(solution, "xmin")
    assert -force[0] == pytest.approx(-suction * 1.0 / stretch, rel=1e-8)
