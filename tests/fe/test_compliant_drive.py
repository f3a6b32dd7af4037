"""The compliant bond (Robin condition towards a moving anchor, ``Spring(..., anchor=g)``): exact
solutions on the 4 x 1 x 1 mm block, and the rigid (Dirichlet) drive as its limit k -> inf."""

import numpy as np
import pytest
from scipy.optimize import brentq

from cardiocal.fe import (
    Fixed,
    NeoHookean,
    PrescribedDisplacement,
    Spring,
    reaction,
    solve_quasistatic,
)
from cardiocal.fe.boundary import rotation_matrix

LENGTH, AREA, MU = 4.0, 1.0, 10.0
AXIS_POINT = np.array([0.0, 0.5, 0.5])  # centre of the xmin face


def rigid_motion(angle_rad: float, shift_mm: tuple[float, float, float]):
    """``g(X, t)``: rotation by t * angle about the x axis through the xmin face's centre, then t *
    shift."""

    def g(X: np.ndarray, t: float) -> np.ndarray:
        x0 = AXIS_POINT[:, None]
        x = (
            x0
            + rotation_matrix((1.0, 0.0, 0.0), t * angle_rad) @ (X - x0)
            + t * np.asarray(shift_mm)[:, None]
        )
        return x - X

    return g


def test_free_block_follows_its_anchor_without_stress(beam_mesh):
    """Only the xmin face bonded (k = 50 kPa/mm) to an anchor in rigid motion: u = g everywhere
    (zero energy), so the bond carries no traction and the stress is zero."""
    g = rigid_motion(0.6, (-0.8, 0.3, 0.2))
    solution = solve_quasistatic(
        beam_mesh, NeoHookean(MU), [Spring("xmin", 50.0, anchor=g)], [0.5, 1.0]
    )
    X = solution.space.nodes_mm
    for step, t in enumerate(solution.times):
        np.testing.assert_allclose(solution.displacement_mm[step], g(X, t).T, atol=1e-9)
    # the pressure balances P_W(I) = mu I: zero Cauchy stress
    np.testing.assert_allclose(solution.pressure_kpa[-1], MU, atol=1e-7)


def _pulled_bar(beam_mesh, k: float, d: float):
    """Bar fixed axially at xmax (lateral contraction free), xmin bonded (normal k, no tangential
    stiffness) to an anchor translated by -d along x: uniaxial tension."""
    anchor = lambda X, t: np.vstack([-t * d + 0 * X[0], 0 * X[0], 0 * X[0]])  # noqa: E731
    bcs = [
        Fixed("xmax", (0,)),
        Fixed("ymin", (1,)),
        Fixed("zmin", (2,)),
        Spring("xmin", k, 0.0, anchor=anchor),
    ]
    return solve_quasistatic(beam_mesh, NeoHookean(MU), bcs, [0.5, 1.0])


def test_bar_pulled_through_the_bond_is_the_exact_uniaxial_state(beam_mesh):
    """Finite strain: nominal stress mu (l - l^-2) = k (d - (l - 1) L) (the bond's traction per
    reference area), u = ((l - 1)(X - L), (l^-1/2 - 1) Y, (l^-1/2 - 1) Z): P2 holds it exactly."""
    k, d = 4.0, 1.0
    solution = _pulled_bar(beam_mesh, k, d)
    stretch = brentq(lambda s: MU * (s - s**-2) - k * (d - (s - 1) * LENGTH), 1.0, 1.0 + d / LENGTH)
    X = solution.space.nodes_mm
    c = stretch**-0.5 - 1
    exact = np.vstack([(stretch - 1) * (X[0] - LENGTH), c * X[1], c * X[2]]).T
    np.testing.assert_allclose(solution.displacement_mm[-1], exact, atol=1e-9)
    force, _ = reaction(solution, "xmax")
    assert force[0] == pytest.approx(k * (d - (stretch - 1) * LENGTH) * AREA, rel=1e-9)


def test_small_pull_is_the_series_spring(beam_mesh):
    """Small displacement: the bar (E A / L, E = 3 mu for an incompressible solid) in series with
    the bond (k A): force d / (L / (E A) + 1 / (k A)); the bond's gap u - g is force / (k A).
    Linear elasticity is the neo-Hookean law to O(strain) = 1e-4 here."""
    k, d = 15.0, 1e-3
    solution = _pulled_bar(beam_mesh, k, d)
    series = d / (LENGTH / (3 * MU * AREA) + 1 / (k * AREA))
    force, _ = reaction(solution, "xmax")
    assert force[0] == pytest.approx(series, rel=1e-3)
    face = np.isclose(solution.space.nodes_mm[0], 0.0)
    gap = solution.displacement_mm[-1][face, 0] + d
    np.testing.assert_allclose(gap, series / (k * AREA), rtol=1e-3)


def test_stiff_bond_converges_to_the_dirichlet_drive_as_one_over_k(beam_mesh):
    """xmin bonded to an anchor that twists and pulls, xmax fixed: the bonded solution tends to the
    one with u = g prescribed on xmin, the difference ~ 1/k (ten times k: a tenth of it)."""
    g = rigid_motion(0.2, (-0.3, 0.0, 0.0))
    steps = [0.5, 1.0]
    rigid = solve_quasistatic(
        beam_mesh, NeoHookean(MU), [Fixed("xmax"), PrescribedDisplacement("xmin", g)], steps
    )
    differences = []
    for k in (2e4, 2e5):  # k L / mu = 8e3, 8e4 (measured: 3.2e-4 and 3.2e-5 mm)
        bonded = solve_quasistatic(
            beam_mesh, NeoHookean(MU), [Fixed("xmax"), Spring("xmin", k, anchor=g)], steps
        )
        differences.append(np.abs(bonded.displacement_mm[-1] - rigid.displacement_mm[-1]).max())
    scale = np.abs(rigid.displacement_mm[-1]).max()
    assert differences[1] < 2e-4 * scale
    assert differences[0] / differences[1] == pytest.approx(10.0, rel=0.1)


def test_compliant_bond_removes_the_bonded_free_edge_singularity():
    """Unit cube (symmetry planes ymin, zmin, xmax), its xmin face pulled by 0.15 mm: bonded
    rigidly, the largest element strain grows on refinement (the edge with the free faces ymax, zmax
    is singular; measured 0.27 -> 0.39 from h = 0.25 to 0.125 mm); bonded with k = 40 kPa/mm
    (mu / k = 0.25 mm) it is bounded and mesh-independent (measured 0.1121 -> 0.1124)."""
    from cardiocal.fe import element_fields
    from cardiocal.mesh import primitives

    d = 0.15
    g = lambda X, t: np.vstack([-t * d + 0 * X[0], 0 * X[0], 0 * X[0]])  # noqa: E731
    symmetry = [Fixed("xmax", (0,)), Fixed("ymin", (1,)), Fixed("zmin", (2,))]
    largest = {"rigid": [], "bonded": []}
    for h in (0.25, 0.125):
        cube = primitives.beam(1.0, 1.0, 1.0, h)
        for label, drive in (
            ("rigid", PrescribedDisplacement("xmin", g)),
            ("bonded", Spring("xmin", 40.0, anchor=g)),
        ):
            solution = solve_quasistatic(cube, NeoHookean(MU), symmetry + [drive], [0.5, 1.0])
            largest[label].append(
                np.linalg.eigvalsh(element_fields(solution)["green_lagrange"]).max()
            )
    assert largest["rigid"][1] / largest["rigid"][0] > 1.2
    assert largest["bonded"][1] / largest["bonded"][0] == pytest.approx(1.0, abs=0.02)
    assert largest["bonded"][1] < 0.5 * largest["rigid"][1]
