"""Stresses of the fibre laws in post-processing (``evaluate``, ``element_fields``) with a per-point
fibre field and active stress, against the closed form of homogeneous uniaxial stretch along the
fibres.

The beam [0, 4] x [0, 1] x [0, 1] mm is stretched by lambda along x with the faces x = 0, y = 0,
z = 0 on rollers and the lateral faces free: F = diag(lambda, lambda^-1/2, lambda^-1/2) exactly
(P2 holds it), so the Cauchy stress is sigma_xx e_x x e_x with (J = 1, sigma_yy = 0 fixes the
pressure)

    Guccione + active:  sigma_xx = lambda^2 (C e^Q bf E11 + T_a) - lambda^-1 C e^Q bt E22,
                        E11 = (lambda^2 - 1)/2, E22 = (lambda^-1 - 1)/2, Q = bf E11^2 + 2 bt E22^2;
    Holzapfel-Ogden:    sigma_xx = lambda^2 (a e1 + 2 af (lambda^2 - 1) ef) - lambda^-1 a e1,
                        e1 = exp(b (I1 - 3)), ef = exp(bf (lambda^2 - 1)^2), compressed sheets off.

The fibres lie along x with a random sheet about them at every quadrature point: a non-uniform
field (one frame per element and point) that the laws' energies do not see in this state.
"""

import numpy as np
import pytest

from cardiocal.fe import (
    Fixed,
    PrescribedDisplacement,
    element_fields,
    evaluate,
    line_points,
    solve_quasistatic,
)
from cardiocal.fe.cardiac_laws import ActiveStress, CardiacModel, Guccione, HolzapfelOgden
from cardiocal.fe.fibres import FibreField, TruncatedEllipsoid, ellipsoid_fibres, quadrature_points
from cardiocal.fe.solver import Options

STRETCH = 1.1
LENGTH_MM = 4.0
TENSION_KPA = 10.0
OPTIONS = Options()


def _fibres_along_x_with_random_sheets(mesh):
    n_q = quadrature_points(mesh, OPTIONS.quadrature_order).shape[2]
    angle = np.random.default_rng(2).uniform(0, 2 * np.pi, (mesh.t.shape[1], n_q))
    frames = np.zeros(angle.shape + (3, 3))
    frames[..., 0, 0] = 1.0
    frames[..., 1, 1], frames[..., 1, 2] = np.cos(angle), np.sin(angle)
    frames[..., 2, 1], frames[..., 2, 2] = -np.sin(angle), np.cos(angle)
    return FibreField(frames)


def _uniaxial(mesh, law):
    bcs = [
        Fixed("xmin", (0,)),
        Fixed("ymin", (1,)),
        Fixed("zmin", (2,)),
        PrescribedDisplacement(
            "xmax",
            lambda X, t: np.vstack([np.full(X.shape[1], t * (STRETCH - 1) * LENGTH_MM), 0 * X[:2]]),
            (0,),
        ),
    ]
    return solve_quasistatic(mesh, law, bcs, [0.5, 1.0], OPTIONS)


def _guccione_sigma(c, bf, bt, tension):
    e11, e22 = (STRETCH**2 - 1) / 2, (1 / STRETCH - 1) / 2
    scale = c * np.exp(bf * e11**2 + 2 * bt * e22**2)
    return STRETCH**2 * (scale * bf * e11 + tension) - scale * bt * e22 / STRETCH


def _check_uniaxial(solution, sigma_xx):
    points = line_points((0.3, 0.2, 0.7), (3.7, 0.8, 0.3), 7)
    values = evaluate(solution, points)
    expected = np.zeros((7, 3, 3))
    expected[:, 0, 0] = sigma_xx
    np.testing.assert_allclose(
        values.deformation_gradient,
        np.broadcast_to(np.diag([STRETCH, STRETCH**-0.5, STRETCH**-0.5]), (7, 3, 3)),
        atol=1e-8,
    )
    np.testing.assert_allclose(values.cauchy_kpa, expected, atol=1e-6 * sigma_xx)
    centroids = element_fields(solution)["cauchy_kpa"]
    np.testing.assert_allclose(
        centroids, np.broadcast_to(expected[0], centroids.shape), atol=1e-6 * sigma_xx
    )


@pytest.fixture(scope="module")
def fibres(beam_mesh):
    return _fibres_along_x_with_random_sheets(beam_mesh)


def test_guccione_with_active_tension_along_per_point_fibres(beam_mesh, fibres):
    """The active tension enters at the step's load (10 kPa at t = 1), the passive stress with the
    fibre frames."""
    law = CardiacModel(
        Guccione(2.0, 8.0, 2.0, 4.0, fibres), ActiveStress(lambda t: TENSION_KPA * t, fibres)
    )
    solution = _uniaxial(beam_mesh, law)
    _check_uniaxial(solution, _guccione_sigma(2.0, 8.0, 2.0, TENSION_KPA))
    # the first step (load 0.5) has half the tension and half the stretch increment
    half = evaluate(solution, np.array([[2.0], [0.5], [0.5]]), step=0)
    assert half.cauchy_kpa[0, 0, 0] > 0 and half.cauchy_kpa[0, 0, 0] < 0.6 * _guccione_sigma(
        2.0, 8.0, 2.0, TENSION_KPA
    )


def test_holzapfel_ogden_along_per_point_fibres(beam_mesh, fibres):
    law = HolzapfelOgden(fibres)
    solution = _uniaxial(beam_mesh, law)
    i1 = STRETCH**2 + 2 / STRETCH
    e1, ef = np.exp(law.b * (i1 - 3)), np.exp(law.bf * (STRETCH**2 - 1) ** 2)
    _check_uniaxial(
        solution,
        STRETCH**2 * (law.a_kpa * e1 + 2 * law.af_kpa * (STRETCH**2 - 1) * ef)
        - law.a_kpa * e1 / STRETCH,
    )


def test_sampling_a_field_away_from_its_quadrature_points(beam_mesh, fibres):
    """Without a rule: the frame of the element's nearest quadrature point; with a rule: the rule at
    the point."""
    X = quadrature_points(beam_mesh, OPTIONS.quadrature_order)
    cells = np.array([3, 10, 10])
    q = np.array([0, 1, 3])
    points = X[:, cells, q] + 1e-3
    np.testing.assert_array_equal(fibres.sample(points, cells, X).data[:, 0], fibres.data[cells, q])
    from cardiocal.verification.land2015 import ellipsoid_mesh

    mesh = ellipsoid_mesh(0.5)
    field = ellipsoid_fibres(mesh, 2)
    Xe = quadrature_points(mesh, 2)
    inside = Xe[:, :4, 0] * 0.7 + Xe[:, :4, 1] * 0.3
    np.testing.assert_allclose(
        field.sample(inside, np.arange(4), Xe).data[:, 0],
        TruncatedEllipsoid().frames(inside, 90.0, -90.0),
        atol=1e-14,
    )
