"""Small curved meshes shared by the FE tests (built by gmsh once per pytest run)."""

import pytest

from cardiocal.mesh import primitives


@pytest.fixture(scope="session")
def beam_mesh():
    return primitives.beam(4.0, 1.0, 1.0, 0.5)


@pytest.fixture(scope="session")
def tube_mesh():
    return primitives.thick_tube(10.0, 20.0, 30.0, 6.0)


def _central_difference_check(energy, stress, F, eps=1e-6, stress_rtol=1e-6, tangent_rtol=1e-5):
    """``P = dW/dF`` and ``A = dP/dF`` by central differences in each component ``F_kL``.

    ``energy(F)`` gives W (...), ``stress(F, tangent)`` gives ``(P, A)`` with P (..., 3, 3) and
    A (..., 3, 3, 3, 3) laid out [i, J, k, L]; absolute tolerances are 1e-8 of the largest entry.
    """
    import numpy as np

    P, A = stress(F, True)
    for k in range(3):
        for L in range(3):
            dF = np.zeros((3, 3))
            dF[k, L] = eps
            dW = (energy(F + dF) - energy(F - dF)) / (2 * eps)
            np.testing.assert_allclose(
                dW, P[..., k, L], rtol=stress_rtol, atol=1e-8 * np.abs(P).max()
            )
            dP = (stress(F + dF, False)[0] - stress(F - dF, False)[0]) / (2 * eps)
            np.testing.assert_allclose(
                dP, A[..., k, L], rtol=tangent_rtol, atol=1e-8 * np.abs(A).max()
            )


@pytest.fixture(scope="session")
def assert_derivatives():
    """The shared finite-difference check of a law's stress and tangent
    (:func:`_central_difference_check`)."""
    return _central_difference_check
