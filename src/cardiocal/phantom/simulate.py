"""One drive cycle of the phantom (Zhu 2014, sections 4-5): quasi-static, the apex plane driven by
the fitted motion (rigidly bonded, or through a compliant bond), the base fixed or spring-supported,
marker displacements sampled at every step.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from skfem import MeshTet2

from cardiocal.errors import ConvergenceError
from cardiocal.fe import Options, Problem, Solution, locate
from cardiocal.fe.materials import Material
from cardiocal.fe.post import interpolate_p2
from cardiocal.motion import ApexMotionTable
from cardiocal.phantom.drive import BaseSupport, apex_drive, with_rim_hint


@dataclass
class PhantomRun:
    """A simulated cycle: the solution at every time step and the markers' displacements."""

    time_s: np.ndarray  # (n_steps + 1,) including the reference state at t = 0
    marker_ids: tuple[int, ...]
    marker_reference_mm: np.ndarray  # (n_markers, 3)
    marker_displacement_mm: np.ndarray  # (n_steps + 1, n_markers, 3)
    solution: Solution | None
    #: (n_steps + 1, n_markers, 3, 3) du_i/dX_j at the markers (None where a stored run left it out)
    marker_displacement_gradient: np.ndarray | None = None
    #: the problem solved (for its sensitivities; None where a stored run left it out)
    problem: Problem | None = None


def cycle_times(period_s: float, step_s: float) -> np.ndarray:
    """Load steps t_k = k * step over one cycle, t = 0 (rest) excluded."""
    n_steps = int(round(period_s / step_s))
    return np.linspace(0.0, period_s, n_steps + 1)[1:]


def cycle_conditions(
    base: BaseSupport, motion: ApexMotionTable, apex_stiffness_kpa_per_mm: float | None = None
) -> list:
    """The boundary conditions of a cycle: the base support and the apex drive (rigid bond when
    ``apex_stiffness_kpa_per_mm`` is None, else compliant: :func:`apex_drive`)."""
    return base.conditions() + [apex_drive(motion, stiffness_kpa_per_mm=apex_stiffness_kpa_per_mm)]


def simulate_cycle(
    mesh: MeshTet2,
    material: Material,
    motion: ApexMotionTable,
    base: BaseSupport,
    marker_reference_mm: dict[int, np.ndarray],
    step_s: float,
    options: Options = Options(),
    source: str | None = None,
    apex_stiffness_kpa_per_mm: float | None = None,
    guess: Solution | None = None,
) -> PhantomRun:
    """Solve one cycle and sample the markers (module docstring); ``apex_stiffness_kpa_per_mm``:
    None for the rigid apex bond (the paper's), else the compliant bond's k (:func:`apex_drive`);
    ``guess``: a cycle of the same mesh and steps at nearby parameters, whose discretisation is
    shared and whose states start the Newton iterations (:meth:`cardiocal.fe.Problem.solve`)."""
    times = cycle_times(float(motion.time_s[-1] - motion.time_s[0]), step_s) + motion.time_s[0]
    problem = Problem(
        mesh,
        material,
        cycle_conditions(base, motion, apex_stiffness_kpa_per_mm),
        options,
        source,
        space=None if guess is None else guess.space,
    )
    try:
        solution = problem.solve(times, start=float(motion.time_s[0]), guess=guess)
    except (
        ConvergenceError
    ) as error:  # an element inverted at the rigid bond's rim: say so, and the way past it
        raise with_rim_hint(error, mesh, apex_stiffness_kpa_per_mm) from None
    ids = tuple(sorted(marker_reference_mm))
    reference = np.array([marker_reference_mm[i] for i in ids], dtype=float).reshape(-1, 3)
    at_markers, grad_at_markers = interpolate_p2(
        solution.space, solution.displacement_mm, locate(solution, reference.T)
    )  # every step at once
    displacement = np.concatenate([np.zeros((1, len(ids), 3)), at_markers])
    gradient = np.concatenate([np.zeros((1, len(ids), 3, 3)), grad_at_markers])
    return PhantomRun(
        np.concatenate([[motion.time_s[0]], times]),
        ids,
        reference,
        displacement,
        solution,
        gradient,
        problem,
    )
