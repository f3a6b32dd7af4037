"""The assembled tangent of a fibre law with active stress and a follower pressure is the derivative
of the assembled residual (central differences), also where the pressure load is not
conservative."""

import numpy as np

from cardiocal.fe import Fixed, Pressure
from cardiocal.fe.cardiac_laws import ActiveStress, CardiacModel, Guccione
from cardiocal.fe.fibres import FibreField, quadrature_points
from cardiocal.fe.solver import Options, Problem


def _random_frames(shape, seed):
    q, r = np.linalg.qr(np.random.default_rng(seed).standard_normal(shape + (3, 3)))
    q = q * np.sign(np.einsum("...ii->...i", r))[..., None, :]
    q[np.linalg.det(q) < 0, :, 2] *= -1.0
    return np.swapaxes(q, -1, -2)  # rows: orthonormal, right-handed


def _tangent_error(problem, load, seed=3):
    space = problem.space
    rng = np.random.default_rng(seed)
    x = problem.reference_state()
    x[: space.n_u] += 0.03 * rng.standard_normal(space.n_u) * problem.free[: space.n_u]
    x[space.n_u :] += 0.1 * rng.standard_normal(space.n_p)
    _, data, _, skew = problem.residual_and_tangent(x, load)
    K = space.matrix(data)
    dx = 1e-6 * rng.standard_normal(space.n) * problem.free
    plus = problem.residual_and_tangent(x + dx, load, tangent=False)[0]
    minus = problem.residual_and_tangent(x - dx, load, tangent=False)[0]
    product = K @ dx + K.T @ dx - K.diagonal() * dx + (0.0 if skew is None else skew @ dx)
    free = problem.free
    scale = np.abs(product[free]).max()
    return np.abs(product[free] - ((plus - minus) / 2)[free]).max() / scale, skew


def test_fibre_law_active_stress_and_open_pressure_surface(beam_mesh):
    """Per-point random fibres over several element chunks; the pressed face's rim is partly
    free."""
    options = Options(chunk_elements=37)
    n_q = quadrature_points(beam_mesh, options.quadrature_order).shape[2]
    fibres = FibreField(_random_frames((beam_mesh.t.shape[1], n_q), seed=8))
    law = CardiacModel(
        Guccione(2.0, 8.0, 2.0, 4.0, fibres), ActiveStress(lambda t: 20.0 * t, fibres)
    )
    problem = Problem(beam_mesh, law, [Fixed("xmin"), Pressure("zmin", lambda t: 0.8 * t)], options)
    error, skew = _tangent_error(problem, load=0.6)
    assert error < 1e-6
    # the load is not conservative (the face's rim at x = 4, y = 0, 1 is free): a skew part exists
    free = problem.free
    assert abs(skew[free][:, free]).max() > 1e-3 * 0.8
