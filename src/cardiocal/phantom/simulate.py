"""One drive cycle of the phantom (Zhu 2014, sections 4-5): quasi-static, the apex plane driven by
the fitted motion (rigidly bonded, or through a compliant bond), the base fixed or spring-supported,
marker displacements sampled at every step.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from skfem import MeshTet2

from cardiocal.fe import Options, Solution, evaluate, locate, solve_quasistatic
from cardiocal.fe.materials import Material
from cardiocal.motion import ApexMotionTable
from cardiocal.phantom.drive import BaseSupport, apex_drive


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


def cycle_times(period_s: float, step_s: float) -> np.ndarray:
    """Load steps t_k = k * step over one cycle, t = 0 (rest) excluded."""
    n_steps = int(round(period_s / step_s))
    return np.linspace(0.0, period_s, n_steps + 1)[1:]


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
) -> PhantomRun:
    """Solve one cycle and sample the markers (module docstring); ``apex_stiffness_kpa_per_mm``:
    None for the rigid apex bond (the paper's), else the compliant bond's k (:func:`apex_drive`)."""
    times = cycle_times(float(motion.time_s[-1] - motion.time_s[0]), step_s) + motion.time_s[0]
    bcs = base.conditions() + [apex_drive(motion, stiffness_kpa_per_mm=apex_stiffness_kpa_per_mm)]
    solution = solve_quasistatic(mesh, material, bcs, times, options, start=float(motion.time_s[0]), source=source)
    ids = tuple(sorted(marker_reference_mm))
    reference = np.array([marker_reference_mm[i] for i in ids], dtype=float).reshape(-1, 3)
    displacement = np.zeros((times.size + 1, len(ids), 3))
    gradient = np.zeros((times.size + 1, len(ids), 3, 3))
    location = locate(solution, reference.T)
    for step in range(times.size):
        values = evaluate(solution, reference.T, step=step, location=location)
        displacement[step + 1] = values.displacement_mm
        gradient[step + 1] = values.deformation_gradient - np.eye(3)
    return PhantomRun(np.concatenate([[motion.time_s[0]], times]), ids, reference, displacement, solution, gradient)
