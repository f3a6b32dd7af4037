"""Rule-based fibres of the truncated ellipsoid (Land et al. 2015, problem 3) and the fibre field's
indexing."""

import numpy as np
import pytest

from cardiocal.errors import InputError
from cardiocal.fe.fibres import FibreField, TruncatedEllipsoid, uniform_fibres

GEOMETRY = TruncatedEllipsoid()


def _wall_points(t, mu, theta):
    rs, rl = GEOMETRY.radii(t)
    return np.stack(
        [rs * np.sin(mu) * np.cos(theta), rs * np.sin(mu) * np.sin(theta), -rl * np.cos(mu)]
    )


def test_coordinates_invert_the_parametrisation():
    rng = np.random.default_rng(4)
    t, mu, theta = (
        rng.uniform(0, 1, 50),
        rng.uniform(0.05, 1.85, 50),
        rng.uniform(-np.pi, np.pi, 50),
    )
    t2, mu2, theta2 = GEOMETRY.coordinates(_wall_points(t, mu, theta))
    np.testing.assert_allclose(t2, t, atol=1e-12)
    np.testing.assert_allclose(mu2, mu, atol=1e-12)
    np.testing.assert_allclose(theta2, theta, atol=1e-12)


def test_helix_angle_turns_from_longitudinal_through_circumferential():
    """+90 degrees at the endocardium (f along e_mu, apex to base), 0 mid-wall (f along e_theta),
    -90 at the epicardium."""
    theta = np.array([0.3, 0.3, 0.3])
    mu = np.full(3, np.pi / 2)  # equator: e_mu = +z, e_theta = (-sin, cos, 0)
    frames = GEOMETRY.frames(_wall_points(np.array([0.0, 0.5, 1.0]), mu, theta), 90.0, -90.0)
    e_theta = np.array([-np.sin(0.3), np.cos(0.3), 0.0])
    np.testing.assert_allclose(frames[0, 0], [0, 0, 1], atol=1e-12)
    np.testing.assert_allclose(frames[1, 0], e_theta, atol=1e-12)
    np.testing.assert_allclose(frames[2, 0], [0, 0, -1], atol=1e-12)
    np.testing.assert_allclose(
        frames[:, 2], np.tile([np.cos(0.3), np.sin(0.3), 0.0], (3, 1)), atol=1e-12
    )


def test_fibres_follow_the_benchmark_definition():
    """Land's problem-3 formula in his parametrisation x = (r_s sin u cos v, r_s sin u sin v,
    r_l cos u), u in [-pi, -arccos(5 / r_l)]: f = n(dx/du) sin(alpha) + n(dx/dv) cos(alpha),
    alpha = 90 - 180 t degrees."""
    rng = np.random.default_rng(6)
    t, v = rng.uniform(0, 1, 30), rng.uniform(-np.pi, np.pi, 30)
    rs, rl = GEOMETRY.radii(t)
    u = rng.uniform(-np.pi + 0.05, -np.arccos(5.0 / rl))
    X = np.stack([rs * np.sin(u) * np.cos(v), rs * np.sin(u) * np.sin(v), rl * np.cos(u)])
    dxdu = np.stack(
        [rs * np.cos(u) * np.cos(v), rs * np.cos(u) * np.sin(v), -rl * np.sin(u)], axis=-1
    )
    dxdv = np.stack([-rs * np.sin(u) * np.sin(v), rs * np.sin(u) * np.cos(v), 0 * u], axis=-1)
    alpha = np.deg2rad(90.0 - 180.0 * t)[:, None]
    unit = lambda w: w / np.linalg.norm(w, axis=-1, keepdims=True)  # noqa: E731
    f = unit(dxdu) * np.sin(alpha) + unit(dxdv) * np.cos(alpha)
    np.testing.assert_allclose(GEOMETRY.frames(X, 90.0, -90.0)[:, 0], f, atol=1e-12)


def test_frames_are_orthonormal_tangent_to_the_ellipsoids_and_right_handed():
    rng = np.random.default_rng(5)
    t, mu, theta = (
        rng.uniform(0, 1, 40),
        rng.uniform(0.05, 1.85, 40),
        rng.uniform(-np.pi, np.pi, 40),
    )
    X = _wall_points(t, mu, theta)
    frames = GEOMETRY.frames(X, 90.0, -90.0)
    np.testing.assert_allclose(
        np.einsum("naI,nbI->nab", frames, frames),
        np.broadcast_to(np.eye(3), (40, 3, 3)),
        atol=1e-12,
    )
    np.testing.assert_allclose(np.linalg.det(frames), 1.0, atol=1e-12)
    rs, rl = GEOMETRY.radii(t)
    gradient = np.stack(
        [X[0] / rs**2, X[1] / rs**2, X[2] / rl**2], axis=-1
    )  # normal of the ellipsoid through X
    gradient /= np.linalg.norm(gradient, axis=-1, keepdims=True)
    np.testing.assert_allclose(np.einsum("ni,ni->n", frames[:, 2], gradient), 1.0, atol=1e-12)


def test_field_indexing_and_shape_checks():
    data = np.broadcast_to(uniform_fibres((0.0, 0.0, 1.0)).data, (5, 4, 3, 3)).copy()
    field = FibreField(data)
    assert field.frames(slice(1, 3), (2, 4)).shape == (2, 4, 3, 3)
    with pytest.raises(InputError, match="quadrature_order"):
        field.frames(slice(0, 2), (2, 11))
    assert uniform_fibres().frames(None, (7, 2)).shape == (7, 2, 3, 3)
    with pytest.raises(InputError, match="parallel"):
        uniform_fibres((1.0, 0.0, 0.0), (2.0, 0.0, 0.0))
