"""Solver behaviour: bad input, cut-back and regrowth, linear solvers agree, rigid motion."""

import dataclasses

import numpy as np
import pytest
from skfem import MeshTet2

from cardiocal.errors import ConvergenceError, InputError
from cardiocal.fe import (
    Fixed,
    Gent,
    NeoHookean,
    Options,
    PrescribedDisplacement,
    RigidMotion,
    reaction,
    solve_quasistatic,
)
from cardiocal.fe.boundary import piecewise_linear, rotation_matrix
from cardiocal.fe.linear import KrylovSettings
from cardiocal.fe.solver import Problem, extrapolated


def _twist(angle_rad):
    return RigidMotion(
        "xmax",
        axis_point_mm=(4.0, 0.5, 0.5),
        axis_direction=(1.0, 0.0, 0.0),
        theta_rad=lambda t: t * angle_rad,
    )


def test_unknown_boundary_is_named(beam_mesh):
    with pytest.raises(
        InputError, match=r"boundaries\['apex'\]: names no face of the mesh; known: xmax, xmin"
    ):
        Problem(beam_mesh, NeoHookean(10.0), [Fixed("apex")], source="mesh.xdmf")


def test_inverted_element_is_rejected(beam_mesh):
    doflocs = beam_mesh.doflocs.copy()
    element = 7
    a, b = beam_mesh.t[0, element], beam_mesh.t[1, element]
    edge = np.flatnonzero(
        np.all(np.sort(beam_mesh.edges, axis=0) == np.sort([[a], [b]], axis=0), axis=0)
    )[0]
    mid = beam_mesh.nvertices + edge
    # drag the mid-side node of edge (a, b) far across the element: its Jacobian changes sign
    doflocs[:, mid] = doflocs[:, mid] + 3.0 * (
        doflocs[:, beam_mesh.t[2, element]] - doflocs[:, mid]
    )
    bad = MeshTet2(doflocs, beam_mesh.t, beam_mesh.boundaries)
    with pytest.raises(InputError, match=r"bad.xdmf: mesh: .* inverted or degenerate element"):
        Problem(bad, NeoHookean(10.0), [Fixed("xmin")], source="bad.xdmf")


def test_degenerate_element_is_rejected(beam_mesh):
    doflocs = beam_mesh.doflocs.copy()
    t = beam_mesh.t[:, 3]
    doflocs[:, t[3]] = doflocs[:, t[0]]  # collapse a vertex onto another one
    bad = MeshTet2(doflocs, beam_mesh.t, beam_mesh.boundaries)
    with pytest.raises(InputError, match="inverted or degenerate"):
        Problem(bad, NeoHookean(10.0), [Fixed("xmin")])


def test_unconvergeable_step_names_the_step(beam_mesh):
    """Gent's energy locks at I1 - 3 = Jm: a stretch past it can never converge."""
    pull = PrescribedDisplacement(
        "xmax", lambda X, t: np.vstack([t * X[0], 0 * X[0], 0 * X[0]]), components=(0,)
    )
    bcs = [Fixed("xmin", (0,)), Fixed("ymin", (1,)), Fixed("zmin", (2,)), pull]
    with pytest.raises(
        ConvergenceError, match=r"load step 1 \(load 1\): no convergence .* after 3 cut-backs"
    ):
        solve_quasistatic(beam_mesh, Gent(10.0, 1.0), bcs, [0.1, 1.0], Options(max_cutbacks=3))


def test_cutback_recovers_a_large_step(beam_mesh):
    """A 150 degree twist in one step needs cut-backs; the result equals the one from small
    steps."""
    bcs = [Fixed("xmin"), _twist(np.deg2rad(150.0))]
    one = solve_quasistatic(beam_mesh, NeoHookean(10.0), bcs, [1.0])
    many = solve_quasistatic(beam_mesh, NeoHookean(10.0), bcs, np.linspace(0.125, 1.0, 8))
    assert one.cutbacks > 0
    assert many.cutbacks == 0
    np.testing.assert_allclose(one.displacement_mm[-1], many.displacement_mm[-1], atol=1e-8)


def test_rigid_motion_moves_the_face_rigidly(beam_mesh):
    """Twist + pull of the end face: its nodes move exactly by the rigid map; the torque opposes the
    twist."""
    angle, w = np.deg2rad(40.0), 0.3
    motion = RigidMotion(
        "xmax",
        (4.0, 0.5, 0.5),
        (1.0, 0.0, 0.0),
        theta_rad=piecewise_linear([0, 1], [0, angle]),
        w_mm=piecewise_linear([0, 1], [0, w]),
    )
    solution = solve_quasistatic(beam_mesh, NeoHookean(10.0), [Fixed("xmin"), motion], [0.5, 1.0])
    nodes = solution.space.ubasis.get_dofs("xmax").all()
    X = solution.space.nodes_mm[:, nodes]
    x0 = np.array([[4.0], [0.5], [0.5]])
    expected = x0 + rotation_matrix((1, 0, 0), angle) @ (X - x0) + np.array([[w], [0], [0]]) - X
    np.testing.assert_allclose(solution.displacement_mm[-1][nodes], expected.T, atol=1e-12)
    force, moment = reaction(solution, "xmax", moment_point_mm=(4.0 + w, 0.5, 0.5))
    assert force[0] > 0 and moment[0] > 0  # the face resists the imposed extension and twist
    # the body is in equilibrium: the reactions of both ends balance
    f0, m0 = reaction(solution, "xmin", moment_point_mm=(4.0 + w, 0.5, 0.5))
    np.testing.assert_allclose(force + f0, 0.0, atol=1e-8 * abs(force[0]))
    np.testing.assert_allclose(moment + m0, 0.0, atol=1e-8 * abs(moment[0]))


def test_pardiso_and_scipy_agree(beam_mesh):
    bcs = [Fixed("xmin"), _twist(np.deg2rad(30.0))]
    a = solve_quasistatic(beam_mesh, NeoHookean(10.0), bcs, [1.0], Options(linear_solver="pardiso"))
    b = solve_quasistatic(beam_mesh, NeoHookean(10.0), bcs, [1.0], Options(linear_solver="scipy"))
    np.testing.assert_allclose(a.displacement_mm, b.displacement_mm, atol=1e-9)


def test_bad_options_and_steps(beam_mesh):
    with pytest.raises(InputError, match="fe.linear_solver"):
        Options(linear_solver="mumps")
    with pytest.raises(InputError, match="load_steps: must increase strictly"):
        solve_quasistatic(beam_mesh, NeoHookean(10.0), [Fixed("xmin")], [0.5, 0.5])


def test_fully_prescribed_incompressible_body_is_rejected(beam_mesh):
    faces = [Fixed(name) for name in beam_mesh.boundaries]
    with pytest.raises(
        InputError, match="bcs: every boundary face has its whole displacement prescribed"
    ):
        Problem(beam_mesh, NeoHookean(10.0), faces)
    Problem(beam_mesh, NeoHookean(10.0), faces, Options(bulk_modulus_kpa=1e3))  # well posed


@pytest.mark.parametrize("linear_solver", ["pardiso", "scipy"])
def test_reused_factorisations_meet_the_tolerance_with_fewer_factorisations(
    tube_mesh, linear_solver
):
    """Newton-Krylov preconditioned by stale factorisations: same states, every step converged.

    Rivlin's extension-torsion of the thick tube in 10 load steps: the reused-factorisation run
    converges every step to the paper's relative tolerance (1e-8), agrees with exact Newton
    (a factorisation per iteration) to far below the discretisation error, and factorises at
    most a third as often.
    """
    top = RigidMotion(
        "top",
        (0.0, 0.0, 30.0),
        (0.0, 0.0, 1.0),
        theta_rad=lambda t: t * np.deg2rad(20.0),
        w_mm=lambda t: 6.0 * t,
    )
    bcs = [Fixed("bottom"), top]
    steps = np.linspace(0.1, 1.0, 10)
    fresh = solve_quasistatic(
        tube_mesh,
        NeoHookean(10.0),
        bcs,
        steps,
        Options(linear_solver=linear_solver, reuse_factorisation=False),
    )
    reused = solve_quasistatic(
        tube_mesh,
        NeoHookean(10.0),
        bcs,
        steps,
        Options(linear_solver=linear_solver, reuse_from_dofs=0),
    )
    assert fresh.factorisations == len(fresh.iterations)
    assert reused.factorisations <= len(reused.iterations) / 3
    assert any(record.krylov_iterations > 0 for record in reused.iterations)
    assert reused.relative_residuals.shape == (10, 2)
    assert np.all(reused.relative_residuals <= 1e-8)
    np.testing.assert_allclose(
        reused.displacement_mm,
        fresh.displacement_mm,
        atol=1e-7 * np.abs(fresh.displacement_mm).max(),
    )


def test_a_step_that_inverts_elements_names_them(beam_mesh):
    """Crushing the 4 mm beam to 0.2 mm in one step inverts elements: the error says which and
    where."""
    crush = PrescribedDisplacement(
        "xmax", lambda X, t: np.vstack([-3.8 * t + 0 * X[0], 0 * X[0], 0 * X[0]])
    )
    with pytest.raises(
        ConvergenceError,
        match=(
            r"J <= 0 in \d+ element\(s\) from \d+ \(first at \(-?\d+\.\d, -?\d+\.\d, -?\d+\.\d\) "
            r"mm\)"
        ),
    ) as error:
        solve_quasistatic(
            beam_mesh,
            NeoHookean(10.0),
            [Fixed("xmin"), crush],
            [1.0],
            Options(max_cutbacks=0, line_search_halvings=0),
        )
    assert f"from {error.value.element} " in str(
        error.value
    )  # the element, for a caller to place (phantom.drive.with_rim_hint)


def test_a_warm_start_that_overflows_falls_back_to_the_extrapolated_guess(beam_mesh):
    """A warm start whose displacements overflow (J not a number) is inadmissible like an inverted
    one: the step starts from the extrapolated guess and converges to the same state."""
    pull = PrescribedDisplacement(
        "xmax", lambda X, t: np.vstack([0.4 * t + 0 * X[0], 0 * X[0], 0 * X[0]])
    )
    problem = Problem(beam_mesh, NeoHookean(10.0), [Fixed("xmin"), pull])
    plain = problem.solve([0.5, 1.0])
    wild = dataclasses.replace(plain, displacement_mm=plain.displacement_mm * 1e200)
    with np.errstate(over="ignore", invalid="ignore"):  # the overflow is the point
        warm = problem.solve([0.5, 1.0], guess=wild)
    np.testing.assert_allclose(warm.displacement_mm, plain.displacement_mm, atol=1e-9)


def test_extrapolation_is_exact_for_a_polynomial_of_its_order():
    """The initial guess is the Lagrange polynomial through the last states: exact for a
    quadratic path through three states at uneven loads (a cut-back), and linear for two."""
    path = lambda t: np.array([1.0 - 2.0 * t + 3.0 * t**2, 0.5 * t**2])  # noqa: E731
    loads = [0.1, 0.15, 0.25]
    history = [(t, path(t)) for t in loads]
    np.testing.assert_allclose(extrapolated(history, 0.4), path(0.4), rtol=1e-13)
    linear = extrapolated(history[1:], 0.4)
    np.testing.assert_allclose(
        linear, path(0.15) + (0.4 - 0.15) / 0.1 * (path(0.25) - path(0.15)), rtol=1e-13
    )
    with pytest.raises(InputError, match="fe.extrapolation_order: must be 0, 1 or 2, got 3"):
        Options(extrapolation_order=3)


def test_a_looser_first_iteration_solve_reaches_the_same_state_with_fewer_krylov_iterations(
    tube_mesh,
):
    """The iteration imposing a step's Dirichlet increment solved by GMRES to 1e-4 instead of 1e-8:
    the next iteration removes its linear error with the Newton error, so the converged states
    agree to the solver's tolerance, every step converges, and GMRES works less."""
    top = RigidMotion(
        "top",
        (0.0, 0.0, 30.0),
        (0.0, 0.0, 1.0),
        theta_rad=lambda t: t * np.deg2rad(20.0),
        w_mm=lambda t: 6.0 * t,
    )
    bcs = [Fixed("bottom"), top]
    steps = np.linspace(0.1, 1.0, 10)
    runs = {}
    for tolerance in (1e-8, 1e-4):
        options = Options(
            reuse_from_dofs=0, krylov=KrylovSettings(increment_relative_tolerance=tolerance)
        )
        runs[tolerance] = solve_quasistatic(tube_mesh, NeoHookean(10.0), bcs, steps, options)
    strict, loose = runs[1e-8], runs[1e-4]
    assert np.all(loose.relative_residuals <= 1e-8)
    np.testing.assert_allclose(
        loose.displacement_mm,
        strict.displacement_mm,
        atol=1e-7 * np.abs(strict.displacement_mm).max(),
    )
    assert sum(r.krylov_iterations for r in loose.iterations) < sum(
        r.krylov_iterations for r in strict.iterations
    )
