"""Tangent-linear sensitivities of FE solutions (:func:`cardiocal.fe.sensitivities`): an exact
solution's derivatives, and central differences of whole solves on the tube."""

import numpy as np
import pytest
from scipy.optimize import brentq

from cardiocal.errors import InputError
from cardiocal.fe import (
    Fixed,
    NeoHookean,
    Options,
    PrescribedDisplacement,
    Problem,
    RigidMotion,
    Spring,
    Yeoh,
    evaluate,
    flexibility_sensitivity,
    point_sensitivities,
    sensitivities,
)
from cardiocal.fe.boundary import rotation_matrix

LENGTH, MU = 4.0, 10.0


def test_pulled_bar_sensitivities_are_the_exact_ones(beam_mesh):
    """Bar fixed axially at xmax, xmin bonded (normal stiffness k) to an anchor pulled by d: the
    stretch solves F = mu (l - l^-2) - k (d - (l - 1) L) = 0 and
    u = ((l - 1)(X - L), (l^-1/2 - 1) Y, (l^-1/2 - 1) Z), so
    du/dtheta = dl/dtheta (X - L, -Y / (2 l^3/2), -Z / (2 l^3/2)) with
    dl/dtheta = -(dF/dtheta) / (dF/dl): dF/dmu = l - l^-2, dF/dk = -(d - (l - 1) L)."""
    d = 1.0
    anchor = lambda X, t: np.vstack([-t * d + 0 * X[0], 0 * X[0], 0 * X[0]])  # noqa: E731

    def problem_of(theta):
        return NeoHookean(theta[0]), [
            Fixed("xmax", (0,)),
            Fixed("ymin", (1,)),
            Fixed("zmin", (2,)),
            Spring("xmin", theta[1], 0.0, anchor=anchor),
        ]

    theta = np.array([MU, 4.0])
    problem = Problem(beam_mesh, *problem_of(theta))
    solution = problem.solve([0.5, 1.0])
    found = sensitivities(problem_of, ("mu_kpa", "k_kpa_per_mm"), theta, problem, solution)
    X = problem.space.nodes_mm
    for step, t in enumerate(solution.times):
        mu, k = theta
        pull = t * d
        stretch = brentq(
            lambda s, mu=mu, k=k, pull=pull: mu * (s - s**-2) - k * (pull - (s - 1) * LENGTH),
            1.0,
            1.0 + pull / LENGTH,
        )
        dF_dl = mu * (1 + 2 * stretch**-3) + k * LENGTH
        for j, dF in enumerate((stretch - stretch**-2, -(pull - (stretch - 1) * LENGTH))):
            dl = -dF / dF_dl
            exact = (
                dl
                * np.vstack(
                    [X[0] - LENGTH, -0.5 * stretch**-1.5 * X[1], -0.5 * stretch**-1.5 * X[2]]
                ).T
            )
            np.testing.assert_allclose(
                found.displacement_mm[step, j], exact, atol=1e-9 * np.abs(exact).max()
            )


def twist_and_press(X: np.ndarray, t: float) -> np.ndarray:
    """Anchor of the tube's top: turned by t 0.3 rad about z and pressed down by t 3 mm."""
    return rotation_matrix((0.0, 0.0, 1.0), 0.3 * t) @ X + np.array([[0.0], [0.0], [-3.0 * t]]) - X


def tube_problem_of(theta):
    """The phantom's FE parameters on the tube: shear modulus, Yeoh stiffening C2/C1, base-support
    stiffness (bottom on an elastic foundation) and the stiffness of the top's bond to its drive."""
    mu, stiffening, base_k, bond_k = theta
    return Yeoh(0.5 * mu, 0.5 * stiffening * mu, 0.0), [
        Spring("bottom", base_k),
        Spring("top", bond_k, anchor=twist_and_press),
    ]


def test_tube_sensitivities_match_central_differences_of_whole_solves(tube_mesh):
    """Each parameter's du/dtheta (twisted and pressed tube, two load steps) agrees with the central
    difference of two full Newton solves to 1e-6 relative (steps 1e-4 relative: truncation
    O(1e-8), the solves converged to 1e-12), at the nodes and, interpolated, at points inside
    the wall (as the phantom's markers)."""
    options = Options(relative_tolerance=1e-12, absolute_tolerance=1e-13)
    theta = np.array([10.0, 0.8, 5.0, 40.0])
    names = ("mu_kpa", "stiffening", "base_k_kpa_per_mm", "bond_k_kpa_per_mm")
    problem = Problem(tube_mesh, *tube_problem_of(theta), options)
    steps = [0.5, 1.0]
    solution = problem.solve(steps)
    found = sensitivities(tube_problem_of, names, theta, problem, solution)
    angle = np.array([0.3, 2.0, 4.1])
    points = np.vstack([15.0 * np.cos(angle), 15.0 * np.sin(angle), [8.0, 15.0, 24.0]])
    at_points = point_sensitivities(solution, found.displacement_mm, points)
    for j, name in enumerate(names):
        h = 1e-4 * theta[j]
        shift = h * np.eye(theta.size)[j]
        plus, minus = (
            Problem(tube_mesh, *tube_problem_of(theta + s), options, space=problem.space).solve(
                steps
            )
            for s in (shift, -shift)
        )
        difference = (plus.displacement_mm - minus.displacement_mm) / (2 * h)
        tangent = found.displacement_mm[:, j]
        assert np.abs(tangent).max() > 1e-3 / theta[j], name  # every parameter moves the tube
        error = np.abs(tangent - difference).max() / np.abs(difference).max()
        assert error < 1e-6, (name, error)
        for step in range(len(steps)):
            moved = (
                evaluate(plus, points, step).displacement_mm
                - evaluate(minus, points, step).displacement_mm
            ) / (2 * h)
            np.testing.assert_allclose(at_points[step, j], moved, atol=1e-6 * np.abs(moved).max())
        pressure = (plus.pressure_kpa - minus.pressure_kpa) / (2 * h)
        assert np.abs(found.pressure_kpa[:, j] - pressure).max() < 1e-6 * np.abs(pressure).max(), (
            name
        )


def test_sensitivities_on_a_reused_factorisation_are_the_direct_ones(tube_mesh):
    """From ``reuse_from_dofs`` unknowns the step solves are GMRES preconditioned by an earlier
    step's factorisation (forced here on the tube): the same sensitivities to 1e-7 relative (GMRES
    residual 1e-10 relative), ten times within their check against whole solves (1e-6, above)."""
    theta = np.array([10.0, 0.8, 5.0, 40.0])
    names = ("mu_kpa", "stiffening", "base_k_kpa_per_mm", "bond_k_kpa_per_mm")
    found = {}
    for reuse_from in (10**9, 0):
        options = Options(
            relative_tolerance=1e-12, absolute_tolerance=1e-13, reuse_from_dofs=reuse_from
        )
        problem = Problem(tube_mesh, *tube_problem_of(theta), options)
        solution = problem.solve([0.25, 0.5, 0.75, 1.0])
        found[reuse_from] = sensitivities(tube_problem_of, names, theta, problem, solution)
    direct, reused = found[10**9], found[0]
    for j, name in enumerate(names):
        scale = np.abs(direct.displacement_mm[:, j]).max()
        assert (
            np.abs(reused.displacement_mm[:, j] - direct.displacement_mm[:, j]).max() < 1e-7 * scale
        ), name


def test_bar_pulled_rigidly_has_the_exact_flexibility_sensitivity(beam_mesh):
    """xmin pulled by d through its prescribed axial displacement: as the limit f = 1/k -> 0 of the
    bond of the first test, mu (l - l^-2) f = d - (l - 1) L gives dl/df = -mu (l - l^-2) / L at
    f = 0 (l = 1 + d/L), so du/df = dl/df (X - L, -Y / (2 l^3/2), -Z / (2 l^3/2))."""
    d = 1.0
    pull = lambda X, t: np.vstack([-t * d + 0 * X[0], 0 * X[0], 0 * X[0]])  # noqa: E731
    problem = Problem(
        beam_mesh,
        NeoHookean(MU),
        [
            Fixed("xmax", (0,)),
            Fixed("ymin", (1,)),
            Fixed("zmin", (2,)),
            PrescribedDisplacement("xmin", pull, (0,)),
        ],
    )
    solution = problem.solve([0.5, 1.0])
    found = flexibility_sensitivity(problem, solution, "xmin")
    X = problem.space.nodes_mm
    for step, t in enumerate(solution.times):
        stretch = 1.0 + t * d / LENGTH
        dl = -MU * (stretch - stretch**-2) / LENGTH
        exact = (
            dl
            * np.vstack([X[0] - LENGTH, -0.5 * stretch**-1.5 * X[1], -0.5 * stretch**-1.5 * X[2]]).T
        )
        np.testing.assert_allclose(found[step], exact, atol=1e-9 * np.abs(exact).max())


def test_fixed_base_flexibility_matches_stiff_supports(tube_mesh):
    """The tube as the phantom: base (bottom) fixed, top rigidly turned and pressed. du/df of the
    base at f = 0 against the Richardson extrapolation 2 D(h) - D(2 h) of the one-sided differences
    D(h) = (u(f = h) - u(0)) / h of whole solves on a spring base (error O(h^2))."""
    options = Options(relative_tolerance=1e-12, absolute_tolerance=1e-13)
    drive = RigidMotion(
        "top",
        axis_point_mm=(0.0, 0.0, 30.0),
        axis_direction=(0.0, 0.0, 1.0),
        theta_rad=lambda t: 0.3 * t,
        w_mm=lambda t: -3.0 * t,
    )
    material, steps = NeoHookean(MU), [0.5, 1.0]
    problem = Problem(tube_mesh, material, [Fixed("bottom"), drive], options)
    solution = problem.solve(steps)
    found = flexibility_sensitivity(problem, solution, "bottom")

    def supported(f):
        return (
            Problem(
                tube_mesh,
                material,
                [Spring("bottom", 1.0 / f), drive],
                options,
                space=problem.space,
            )
            .solve(steps)
            .displacement_mm
        )

    h = 1e-4 / MU  # f mu = 1e-4 mm: the base moves by ~1e-4 of the drive
    one_sided = [(supported(f) - solution.displacement_mm) / f for f in (h, 2 * h)]
    extrapolated = 2 * one_sided[0] - one_sided[1]
    assert np.abs(found).max() > 1.0  # the base's flexibility moves the tube
    error = np.abs(found - extrapolated).max() / np.abs(found).max()
    assert error < 1e-5, error


def test_warm_start_from_a_nearby_solution_converges_to_the_same_state_in_fewer_iterations(
    tube_mesh,
):
    """Re-solving at parameters 1 % away with the old solution as the Newton start of every step
    (``Problem.solve(guess=...)``, as a Gauss-Newton fit re-solves at its iterates) gives the cold
    solve's state and needs fewer iterations; a guess at other load steps is refused."""
    options = Options(relative_tolerance=1e-12, absolute_tolerance=1e-13)
    theta = np.array([10.0, 0.8, 5.0, 40.0])
    steps = [0.5, 1.0]
    old = Problem(tube_mesh, *tube_problem_of(theta), options).solve(steps)
    moved = Problem(tube_mesh, *tube_problem_of(1.01 * theta), options, space=old.space)
    cold, warm = moved.solve(steps), moved.solve(steps, guess=old)
    np.testing.assert_allclose(
        warm.displacement_mm, cold.displacement_mm, atol=1e-9 * np.abs(cold.displacement_mm).max()
    )
    assert len(warm.iterations) < len(cold.iterations), (len(warm.iterations), len(cold.iterations))
    with pytest.raises(InputError, match="guess"):
        moved.solve([0.4, 1.0], guess=old)
