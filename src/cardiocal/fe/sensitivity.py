"""Tangent-linear sensitivities of a converged quasi-static solution to model parameters.

At a converged load step the residual vanishes, R(x(theta), theta) = 0, so differentiating gives

    K dx/dtheta_j = - dR/dtheta_j,     K = dR/dx the consistent tangent of the Newton iterations,

with dx/dtheta_j = 0 at the Dirichlet dofs (a prescribed motion does not depend on the
parameters). The law is hyperelastic and the supports elastic, so each step's equilibrium depends
on its load only (no history): one linear solve per parameter a step, with the factorisation of
that step's tangent (from ``Options.reuse_from_dofs`` unknowns, GMRES on the tangent preconditioned
by an earlier step's factorisation, as the Newton iterations do), costs a fraction of the Newton
iterations that found the state.
dR/dtheta_j is the central difference of the residual at the fixed state x between the problems of
theta_j +- h_j: exact up to rounding for a parameter the residual is linear in (a shear modulus, a
spring stiffness), O(h_j^2) otherwise. Camera and clock parameters act after the FE and need none.

A face whose displacement is prescribed (a fixed base, a rigidly bonded drive) is the limit
k -> inf of an elastic support or bond towards the same motion g, whose flexibility f = 1/k
(mm/kPa) is then a parameter with the prescribed problem at f = 0 (:func:`flexibility_sensitivity`).
On the face the support's equation k M (u - g) = -R_b (M the face's mass matrix, R_b the body's
nodal force on the face: the reaction of the prescribed problem) gives u_b = g - f M^-1 R_b, so

    du_b/df = -M^-1 R_b   on the face,      K_ff du_f/df = -K_fb du_b/df   inside,

the linearised response to that change of the prescribed values
(:meth:`Problem.dirichlet_response`). For the phantom's base compliance c = mu / k,
du/dc = (du/df) / mu.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from scipy.sparse.linalg import splu

from cardiocal.errors import InputError
from cardiocal.fe.boundary import BoundaryCondition, Spring
from cardiocal.fe.linear import make_linear_solver
from cardiocal.fe.materials import Material
from cardiocal.fe.solver import Problem, Solution, _spring_matrix, boundary_facets

#: GMRES tolerance of a step's sensitivity solves on a reused factorisation (the solver's own policy
#: from ``Options.reuse_from_dofs`` unknowns, as its Newton iterations)
SENSITIVITY_TOLERANCE = 1e-10


@dataclass(frozen=True)
class Sensitivities:
    """d(solution)/d(parameter) at every load step of a solution, per unit of each parameter."""

    names: tuple[str, ...]
    values: np.ndarray  # (n_parameters,) the parameters they were taken at
    times: np.ndarray  # (n_steps,) load parameter of each step
    displacement_mm: (
        np.ndarray
    )  # (n_steps, n_parameters, n_nodes, 3): du/dtheta, mm per unit of theta
    pressure_kpa: (
        np.ndarray
    )  # (n_steps, n_parameters, n_vertices): dp/dtheta, kPa per unit of theta


def sensitivities(
    problem_of: Callable[[np.ndarray], tuple[Material, Sequence[BoundaryCondition]]],
    names: Sequence[str],
    values: Sequence[float],
    problem: Problem,
    solution: Solution,
    relative_step: float = 1e-6,
) -> Sensitivities:
    """du/dtheta and dp/dtheta of ``solution`` (a solve of ``problem``, the problem at ``values``)
    for the parameters ``names`` (module docstring).

    ``problem_of(theta)`` returns the material and the boundary conditions at parameters ``theta``
    (the mesh and options are ``problem``'s); the central-difference step of parameter j is
    ``relative_step * max(|theta_j|, 1)``.
    """
    theta = np.asarray(values, dtype=float)
    if theta.ndim != 1 or theta.size != len(names) or not np.all(np.isfinite(theta)):
        raise InputError(
            problem.source,
            "sensitivities.values",
            f"expected {len(names)} finite values, got {values!r}",
        )
    space = problem.space

    def variant(shift: np.ndarray) -> Problem:
        material, bcs = problem_of(theta + shift)
        return Problem(space.mesh, material, bcs, problem.options, problem.source, space=space)

    steps = relative_step * np.maximum(np.abs(theta), 1.0)
    pairs = [
        (variant(h * e), variant(-h * e), h) for h, e in zip(steps, np.eye(theta.size), strict=True)
    ]
    free = problem.free
    n_steps = solution.times.size
    du = np.zeros((n_steps, theta.size, space.n_u))
    dp = np.zeros((n_steps, theta.size, space.n - space.n_u))
    options = problem.options
    reuse = options.reuse_factorisation and space.n >= options.reuse_from_dofs
    linear = make_linear_solver(options.linear_solver, options.krylov if reuse else None)
    try:
        for k, load in enumerate(solution.times):
            x = np.concatenate([solution.displacement_mm[k].ravel(), solution.pressure_kpa[k]])
            upper, skew = problem.constrained_tangent(x, float(load))
            if not reuse:
                linear.direct.factorise(upper, skew)
            for j, (plus, minus, h) in enumerate(pairs):
                d_residual = (
                    plus.residual_and_tangent(x, float(load), tangent=False)[0]
                    - minus.residual_and_tangent(x, float(load), tangent=False)[0]
                ) / (2.0 * h)
                rhs = np.where(free, -d_residual, 0.0)
                dx = (
                    linear.solve(upper, rhs, skew, SENSITIVITY_TOLERANCE)
                    if reuse
                    else linear.direct.solve(rhs)
                )
                du[k, j], dp[k, j] = dx[: space.n_u], dx[space.n_u :]
    finally:
        linear.close()
    return Sensitivities(
        tuple(names), theta, solution.times.copy(), du.reshape(n_steps, theta.size, -1, 3), dp
    )


def flexibility_sensitivity(problem: Problem, solution: Solution, boundary: str) -> np.ndarray:
    """du/df (n_steps, n_nodes, 3), mm per (mm/kPa), at f = 0 of replacing the prescribed
    displacement on ``boundary`` by a support (or bond, towards the same motion) of flexibility
    f = 1/k on the prescribed components (module docstring)."""
    space = problem.space
    dofs = problem.dirichlet_boundary_dofs(boundary).ravel()
    unit = _spring_matrix(
        space.mesh, boundary_facets(space.mesh, boundary, problem.source), Spring(boundary, 1.0)
    )
    mass = splu(unit[dofs][:, dofs].tocsc())
    linear = make_linear_solver(problem.options.linear_solver)
    out = np.zeros((solution.times.size, space.n_u))
    try:
        for k, load in enumerate(solution.times):
            x = np.concatenate([solution.displacement_mm[k].ravel(), solution.pressure_kpa[k]])
            change = np.zeros(space.n)
            change[dofs] = -mass.solve(
                solution.reaction_mn[k].ravel()[dofs]
            )  # R_b, stored with the solution
            out[k] = problem.dirichlet_response(x, float(load), change, linear.direct)[: space.n_u]
    finally:
        linear.close()
    return out.reshape(solution.times.size, -1, 3)
