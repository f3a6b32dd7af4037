"""Patch tests: homogeneous uniaxial stretch is reproduced exactly (P2 contains linear fields)."""

import numpy as np
import pytest

from cardiocal.fe import (
    Fixed,
    MooneyRivlin,
    NeoHookean,
    Options,
    PrescribedDisplacement,
    Spring,
    Yeoh,
    reaction,
    solve_quasistatic,
)
from cardiocal.fe.kinematics import invariants

LENGTH, AREA = 4.0, 1.0


def _uniaxial_stress(law, stretch):
    """Incompressible uniaxial Cauchy stress: sigma = 2 W1 B - 2 W2 B^-1 - p I with sigma_yy = 0."""
    F = np.diag([stretch, stretch**-0.5, stretch**-0.5])[None]
    i1, i2 = invariants(F, isochoric=False, need_i2=True, tangent=False)
    d = law.derivatives(i1.value, i2.value)
    w1, w2 = float(np.asarray(d.w1).ravel()[0]), float(np.asarray(d.w2).ravel()[0])
    p = 2 * w1 / stretch - 2 * w2 * stretch
    return 2 * w1 * stretch**2 - 2 * w2 / stretch**2 - p


def _symmetry():
    return [Fixed("xmin", (0,)), Fixed("ymin", (1,)), Fixed("zmin", (2,))]


@pytest.mark.parametrize(
    "law",
    [NeoHookean(10.0), MooneyRivlin(3.0, 2.0), Yeoh(5.0, 1.5, 0.4)],
    ids=lambda law: type(law).__name__,
)
def test_uniaxial_stretch_is_exact(beam_mesh, law):
    stretch = 1.5
    pull = PrescribedDisplacement(
        "xmax",
        lambda X, t: np.vstack([t * (stretch - 1) * X[0], 0 * X[0], 0 * X[0]]),
        components=(0,),
    )
    solution = solve_quasistatic(beam_mesh, law, _symmetry() + [pull], [0.5, 1.0])
    X = solution.space.nodes_mm
    exact = np.vstack(
        [(stretch - 1) * X[0], (stretch**-0.5 - 1) * X[1], (stretch**-0.5 - 1) * X[2]]
    ).T
    np.testing.assert_allclose(solution.displacement_mm[-1], exact, atol=1e-9)
    force, _ = reaction(solution, "xmax")
    # nominal force = sigma_xx * deformed area = sigma_xx * A0 / stretch
    assert force[0] == pytest.approx(_uniaxial_stress(law, stretch) * AREA / stretch, rel=1e-9)


def test_spring_support_balances_the_pull(beam_mesh):
    """Block pulled at xmax on a normal spring at xmin: mu (l - l^-2) A = k s A, s + (l - 1) L =
    d."""
    mu, k, d = 10.0, 4.0, 1.0
    bcs = [
        Fixed("ymin", (1,)),
        Fixed("zmin", (2,)),
        Spring("xmin", normal_stiffness_kpa_per_mm=k, tangential_stiffness_kpa_per_mm=0.0),
        PrescribedDisplacement(
            "xmax", lambda X, t: np.vstack([t * d + 0 * X[0], 0 * X[0], 0 * X[0]]), components=(0,)
        ),
    ]
    solution = solve_quasistatic(beam_mesh, NeoHookean(mu), bcs, [0.5, 1.0])
    from scipy.optimize import brentq

    stretch = brentq(lambda s: mu * (s - s**-2) - k * (d - (s - 1) * LENGTH), 1.0, 1.0 + d / LENGTH)
    shift = d - (stretch - 1) * LENGTH
    X = solution.space.nodes_mm
    exact = np.vstack(
        [shift + (stretch - 1) * X[0], (stretch**-0.5 - 1) * X[1], (stretch**-0.5 - 1) * X[2]]
    ).T
    np.testing.assert_allclose(solution.displacement_mm[-1], exact, atol=1e-9)
    force, _ = reaction(solution, "xmax")
    assert force[0] == pytest.approx(k * shift * AREA, rel=1e-9)


def test_nearly_incompressible_approaches_incompressible(beam_mesh):
    """Penalised volume change: J - 1 = O(mu / kappa), and the force tends to the incompressible
    one."""
    stretch = 1.5
    pull = PrescribedDisplacement(
        "xmax",
        lambda X, t: np.vstack([t * (stretch - 1) * X[0], 0 * X[0], 0 * X[0]]),
        components=(0,),
    )
    exact = _uniaxial_stress(NeoHookean(10.0), stretch) * AREA / stretch
    errors = []
    for kappa in (1e3, 1e5):
        solution = solve_quasistatic(
            beam_mesh,
            NeoHookean(10.0),
            _symmetry() + [pull],
            [0.5, 1.0],
            Options(bulk_modulus_kpa=kappa),
        )
        errors.append(abs(reaction(solution, "xmax")[0][0] / exact - 1))
    assert errors[0] < 1e-2
    assert errors[1] < 2e-4
    assert errors[1] < errors[0] / 50  # error ~ 1/kappa
