"""Fibre laws and active stress: stress is the derivative of the energy, the tangent that of the
stress, and the laws have the symmetries their definitions give them."""

import numpy as np
import pytest

from cardiocal.errors import InputError
from cardiocal.fe.cardiac_laws import ActiveStress, CardiacModel, Guccione, HolzapfelOgden
from cardiocal.fe.fibres import FibreField, TruncatedEllipsoid, uniform_fibres
from cardiocal.fe.kinematics import determinant_and_inverse_transpose, green_lagrange


def _field(n=6, seed=0):
    """Rule-based frames of the benchmark ventricle at n points in its wall, shaped (n, 1, 3, 3)."""
    rng = np.random.default_rng(seed)
    t, mu, theta = rng.uniform(0, 1, n), rng.uniform(0.3, 1.8, n), rng.uniform(-np.pi, np.pi, n)
    geometry = TruncatedEllipsoid()
    rs, rl = geometry.radii(t)
    X = np.stack(
        [rs * np.sin(mu) * np.cos(theta), rs * np.sin(mu) * np.sin(theta), -rl * np.cos(mu)]
    )
    return FibreField(geometry.frames(X, 90.0, -90.0)[:, None])


def _deformations(n=6, seed=1, amplitude=0.15):
    rng = np.random.default_rng(seed)
    F = np.eye(3) + amplitude * rng.standard_normal((n, 1, 3, 3))
    assert np.all(determinant_and_inverse_transpose(F)[0] > 0)
    return F


FIBRES = _field()
LAWS = {
    "guccione": Guccione(2.0, 8.0, 2.0, 4.0, FIBRES),
    "guccione_of_C": Guccione(2.0, 8.0, 2.0, 4.0, FIBRES, deviatoric=False),
    "holzapfel_ogden": HolzapfelOgden(FIBRES),
    "holzapfel_ogden_of_C": HolzapfelOgden(FIBRES, deviatoric=False),
    "active": ActiveStress(lambda t: 60.0 * t, FIBRES),
    "guccione_active": CardiacModel(
        Guccione(2.0, 8.0, 2.0, 4.0, FIBRES), ActiveStress(lambda t: 60.0 * t, FIBRES)
    ),
}


def _energy(law, F, load):
    """Energy whose derivative the law's stress is (the active part: T_a/2 (I4f - 1) at fixed
    T_a)."""
    if isinstance(law, ActiveStress):
        f = law.fibres.frames(None, F.shape[:-2])[..., 0, :]
        return 0.5 * 60.0 * load * (np.einsum("...kI,...kJ,...I,...J->...", F, F, f, f) - 1.0)
    if isinstance(law, CardiacModel):
        return _energy(law.passive, F, load) + _energy(law.active, F, load)
    return law.energy(F)


@pytest.mark.parametrize("name", LAWS)
def test_stress_and_tangent_are_derivatives(name, assert_derivatives):
    law, load = LAWS[name], 0.7
    assert_derivatives(
        lambda F: _energy(law, F, load),
        lambda F, tangent: law.stress_and_tangent(F, False, tangent, None, load),
        _deformations(),
    )


def test_guccione_with_equal_exponents_is_isotropic():
    """bf = bt = bfs: Q = b E:E, so the energy does not depend on the frame (Land 2015 problem
    2)."""
    F = _deformations()
    law = Guccione(10.0, 1.0, 1.0, 1.0, FIBRES, deviatoric=False)
    E = green_lagrange(F)
    np.testing.assert_allclose(
        law.energy(F), 5.0 * np.expm1(np.einsum("...ij,...ij->...", E, E)), rtol=1e-12
    )


def test_guccione_is_transversely_isotropic_about_the_fibre():
    """Turning the sheet about the fibre leaves the energy unchanged; swapping fibre and sheet does
    not."""
    F = _deformations()
    frames = FIBRES.data
    c, s = np.cos(0.7), np.sin(0.7)
    turned = frames.copy()
    turned[..., 1, :] = c * frames[..., 1, :] + s * frames[..., 2, :]
    turned[..., 2, :] = -s * frames[..., 1, :] + c * frames[..., 2, :]
    swapped = frames[..., [1, 0, 2], :] * np.array([1.0, 1.0, -1.0])[:, None]
    energy = Guccione(2.0, 8.0, 2.0, 4.0, FIBRES).energy(F)
    np.testing.assert_allclose(
        Guccione(2.0, 8.0, 2.0, 4.0, FibreField(turned)).energy(F), energy, rtol=1e-12
    )
    assert not np.allclose(
        Guccione(2.0, 8.0, 2.0, 4.0, FibreField(swapped)).energy(F), energy, rtol=1e-3
    )


def test_guccione_fibre_stretch_has_the_closed_form_stress():
    """Uniaxial fibre strain E11 = e (others 0, F = diag(sqrt(1 + 2e), 1, 1)): S11 = C bf e exp(bf
    e^2)."""
    e = 0.1
    F = np.diag([np.sqrt(1 + 2 * e), 1.0, 1.0])[None]
    P, _ = Guccione(
        2.0, 8.0, 2.0, 4.0, uniform_fibres((1.0, 0.0, 0.0)), deviatoric=False
    ).stress_and_tangent(F, False, False)
    assert P[0, 0, 0] / F[0, 0, 0] == pytest.approx(2.0 * 8.0 * e * np.exp(8.0 * e**2), rel=1e-12)
    np.testing.assert_allclose(P[0][~np.eye(3, dtype=bool)], 0.0, atol=1e-14)


def test_holzapfel_ogden_fibres_carry_no_compression():
    """I4f < 1 (fibre shortened): the fibre term is off, the stress is the isotropic one plus the
    sheet's."""
    F = np.diag([0.9, 1.0 / 0.9, 1.0])[None]
    law = HolzapfelOgden(uniform_fibres((1.0, 0.0, 0.0), (0.0, 0.0, 1.0)), deviatoric=False)
    P, _ = law.stress_and_tangent(F, False, False)
    isotropic = law.a_kpa * np.exp(law.b * (np.trace(F[0] @ F[0].T) - 3.0)) * F[0]
    np.testing.assert_allclose(P[0], isotropic, rtol=1e-12, atol=1e-14)


def test_reference_state_needs_no_cells():
    """At F = I a non-uniform field may be evaluated anywhere (stress frame-independent); elsewhere
    it may not."""
    F = np.eye(3)[None]
    P, _ = LAWS["holzapfel_ogden_of_C"].stress_and_tangent(F, False, False)
    np.testing.assert_allclose(P[0], 0.059 * np.eye(3), atol=1e-15)
    P, _ = LAWS["holzapfel_ogden"].stress_and_tangent(F, False, False)
    np.testing.assert_allclose(P[0], 0.0, atol=1e-15)
    with pytest.raises(InputError, match="quadrature"):
        LAWS["guccione"].stress_and_tangent(1.1 * F, False, False)
    with pytest.raises(InputError, match="quadrature"):
        LAWS["active"].stress_and_tangent(F, False, False, None, 1.0)


@pytest.mark.parametrize("name", ["guccione", "holzapfel_ogden"])
def test_split_laws_do_not_resist_dilatation(name):
    """W(F_bar) with F_bar = J^(-1/3) F: a pure dilatation (and its superposition) costs nothing."""
    F = _deformations()
    law = LAWS[name]
    np.testing.assert_allclose(law.energy(1.2 * F), law.energy(F), rtol=1e-12)
    P, _ = law.stress_and_tangent(1.2 * np.eye(3)[None], True, False)
    np.testing.assert_allclose(P, 0.0, atol=1e-13)


def test_frames_must_be_orthonormal():
    with pytest.raises(InputError, match="orthonormal"):
        FibreField(np.diag([1.0, 2.0, 1.0]))
