"""Material laws: stress is the derivative of the energy, the tangent the derivative of the
stress."""

import numpy as np
import pytest

from cardiocal.fe.kinematics import determinant_and_inverse_transpose, invariants
from cardiocal.fe.materials import Gent, MooneyRivlin, NeoHookean, Yeoh, stress_and_tangent

LAWS = [NeoHookean(10.0), MooneyRivlin(3.0, 2.0), Yeoh(5.0, 1.5, 0.4), Gent(10.0, 5.0)]


def _random_F(rng, n=7):
    return np.eye(3) + 0.3 * rng.standard_normal((n, 3, 3))


def _energy(law, F, isochoric):
    i1, i2 = invariants(F, isochoric, need_i2=True, tangent=False)
    return law.energy(i1.value, i2.value)


@pytest.mark.parametrize("isochoric", [False, True])
@pytest.mark.parametrize("law", LAWS, ids=lambda law: type(law).__name__)
def test_stress_and_tangent_are_derivatives(law, isochoric, assert_derivatives):
    F = _random_F(np.random.default_rng(1))
    assert np.all(determinant_and_inverse_transpose(F)[0] > 0)
    assert_derivatives(
        lambda F: _energy(law, F, isochoric),
        lambda F, tangent: stress_and_tangent(law, F, isochoric, tangent=tangent),
        F,
    )


@pytest.mark.parametrize("law", LAWS, ids=lambda law: type(law).__name__)
def test_isochoric_stress_vanishes_under_pure_dilatation(law):
    F = 1.3 * np.eye(3)[None]
    P, _ = stress_and_tangent(law, F, isochoric=True, tangent=False)
    np.testing.assert_allclose(P, 0.0, atol=1e-12)


def test_small_strain_shear_modulus():
    """All laws reduce to shear modulus mu = 2 (W_1 + W_2) at the reference state."""
    gamma = 1e-6
    F = np.eye(3)[None].copy()
    F[0, 0, 1] = gamma
    for law, mu in [
        (NeoHookean(10.0), 10.0),
        (MooneyRivlin(3.0, 2.0), 10.0),
        (Yeoh(5.0, 1.5, 0.4), 10.0),
        (Gent(10.0, 5.0), 10.0),
    ]:
        P, _ = stress_and_tangent(law, F, isochoric=True, tangent=False)
        assert P[0, 0, 1] / gamma == pytest.approx(mu, rel=1e-5)


def test_gent_is_undefined_beyond_locking():
    law = Gent(10.0, 0.5)
    F = np.diag([2.0, 0.7071, 0.7071])[None]
    P, _ = stress_and_tangent(law, F, isochoric=False, tangent=False)
    assert not np.all(np.isfinite(P))
