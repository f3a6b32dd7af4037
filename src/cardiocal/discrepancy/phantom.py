"""The phantom family: what the FE gets wrong about the markers, and which extension fixes it.

Baseline (Zhu 2014): base plane fixed, neo-Hookean, the cameras' clock and scale exact. Under
displacement boundary conditions only, the marker kinematics of an incompressible neo-Hookean body
do not depend on mu (stress scales with mu, equilibrium is homogeneous), so the baseline has no
fitted kinematic parameter; each measured series carries one offset (its unknown rest position).

Candidates (zero = baseline):
- ``base_compliance``: the base plane sits on an elastic support (the paper's suspect);
  parameter ``compliance_mm`` = mu / k, so the support stiffness is k = mu / c (kPa/mm).
- ``material_stiffening``: the gel stiffens with strain beyond neo-Hookean (Yeoh,
  W = C1 (I1 - 3) + C2 (I1 - 3)^2, C1 = mu / 2); parameter ``stiffening`` = C2 / C1.
- ``marker_time_offset``: the cameras' clock lags the drive by ``delay_s``.
- ``camera_scale``: the marker camera's mm-per-pixel scale at the markers' depth is off by the
  factor (1 + ``scale_error``) (markers 1-4 lie nearer the lens than the calibration target).

The FE candidates are evaluated on a surrogate: cycles precomputed at a few parameter values (a
sweep, each value one Snakemake job) and interpolated monotonically (PCHIP) in the parameter for
every marker, component and time step; the other two act on the baseline run directly.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.interpolate import PchipInterpolator

from cardiocal.discrepancy.candidates import Candidate, Parameter, registry
from cardiocal.discrepancy.residuals import second_difference_noise_sd
from cardiocal.fe import NeoHookean, Options, Yeoh
from cardiocal.motion import ApexMotionTable
from cardiocal.phantom.drive import BaseSupport
from cardiocal.phantom.markers import MeasuredComponent, model_at_frames, offset_free_residual
from cardiocal.phantom.simulate import simulate_cycle

COMPONENT_INDEX = {"u": 0, "v": 1, "w": 2}

CANDIDATES = registry(
    Candidate(
        "base_compliance",
        "the base plane is not fixed but rests on an elastic support of stiffness k = mu / compliance",
        (Parameter("compliance_mm", "mm", 0.0, 30.0, 0.0, 2.0),),
    ),
    Candidate(
        "material_stiffening",
        "the hydrogel stiffens with strain beyond neo-Hookean (Yeoh C2 / C1)",
        (Parameter("stiffening", "1", 0.0, 2.0, 0.0, 0.2),),
    ),
    Candidate(
        "marker_time_offset",
        "the marker camera's time stamps are late against the drive (stamp = true time + delay)",
        (Parameter("delay_s", "s", -0.05, 0.05, 0.0, 0.005),),
    ),
    Candidate(
        "camera_scale",
        "the marker camera's mm-per-pixel scale at the markers' depth is off",
        (Parameter("scale_error", "1", -0.1, 0.1, 0.0, 0.01),),
    ),
)

#: candidates that need FE solves (a surrogate over a sweep); the others transform the baseline
FE_CANDIDATES = ("base_compliance", "material_stiffening")


@dataclass(frozen=True)
class CaseTrajectories:
    """Simulated marker displacement of one case on the FE time steps, for every swept value.

    ``displacement_mm[name]`` has shape (n_values, n_steps, n_markers, 3), ordered like
    ``values[name]``; the baseline is ``values[name][0] == 0`` for every FE candidate.
    """

    time_s: np.ndarray
    marker_ids: tuple[int, ...]
    values: dict[str, np.ndarray]
    displacement_mm: dict[str, np.ndarray]

    def at(self, candidate: str | None, value: float) -> np.ndarray:
        """(n_steps, n_markers, 3) at ``value`` of an FE candidate (PCHIP in the parameter)."""
        if candidate is None:
            first = next(iter(self.displacement_mm))
            return self.displacement_mm[first][0]
        grid = self.values[candidate]
        stack = self.displacement_mm[candidate]
        return PchipInterpolator(grid, stack, axis=0, extrapolate=False)(np.clip(value, grid[0], grid[-1]))


class PhantomProblem:
    """:class:`~cardiocal.discrepancy.selection.DiscrepancyProblem` of the phantom markers."""

    base_parameters: tuple[Parameter, ...] = ()
    candidates = CANDIDATES

    def __init__(self, trajectories: dict[str, CaseTrajectories], measured: dict[str, list[MeasuredComponent]]):
        self.trajectories = trajectories
        self.measured = measured
        self.conditions = tuple(sorted(measured))
        self.folds = tuple(((c,), tuple(o for o in self.conditions if o != c)) for c in self.conditions) if len(self.conditions) > 1 else ((self.conditions, self.conditions),)
        self.noise_sd = {f"{case}/{m.name}": second_difference_noise_sd(m.position_mm) for case, ms in measured.items() for m in ms}
        self.nuisance_parameters = len(self.noise_sd)

    def residuals(self, base, candidate, extension, conditions):
        name = candidate.name if candidate else None
        value = float(extension[0]) if candidate else 0.0
        series = {}
        for case in conditions:
            traj = self.trajectories[case]
            displacement = traj.at(name if name in FE_CANDIDATES else None, value)
            for m in self.measured[case]:
                track = displacement[:, traj.marker_ids.index(m.marker), COMPONENT_INDEX[m.component]]
                frame_time = m.time_s - value if name == "marker_time_offset" else m.time_s
                model = model_at_frames(traj.time_s, track, frame_time)
                if name == "camera_scale":
                    model = model * (1.0 + value)
                series[f"{case}/{m.name}"] = offset_free_residual(model, m.position_mm)
        return series


def physics(candidate: str | None, value: float, shear_modulus_kpa: float):
    """(material, base support) of the baseline or of an FE candidate at ``value``."""
    if candidate == "material_stiffening":
        return Yeoh(0.5 * shear_modulus_kpa, 0.5 * value * shear_modulus_kpa, 0.0), BaseSupport()
    if candidate == "base_compliance" and value > 0:
        return NeoHookean(shear_modulus_kpa), BaseSupport(shear_modulus_kpa / value)
    return NeoHookean(shear_modulus_kpa), BaseSupport()


def sweep_case(mesh, motion: ApexMotionTable, references: dict[int, np.ndarray], grid: dict[str, list[float]], shear_modulus_kpa: float, step_s: float, options: Options = Options()) -> CaseTrajectories:
    """Simulate the baseline once and each FE candidate at its grid values (module docstring)."""
    def run(candidate: str | None, value: float):
        material, base = physics(candidate, value, shear_modulus_kpa)
        return simulate_cycle(mesh, material, motion, base, references, step_s, options)

    baseline = run(None, 0.0)
    values, stacks = {}, {}
    for name in FE_CANDIDATES:
        grid_values = np.array(sorted(set([0.0] + [float(v) for v in grid[name]])))
        runs = [baseline.marker_displacement_mm]
        for value in grid_values[1:]:
            runs.append(run(name, value).marker_displacement_mm)
        values[name], stacks[name] = grid_values, np.stack(runs)
    return CaseTrajectories(baseline.time_s, baseline.marker_ids, values, stacks)


def measured_for_case(mesh, tracks_csv, cameras_yaml, settings):
    """(marker references, measured components) of one case from its raw files."""
    from cardiocal.motion import read_cameras, read_marker_tracks
    from cardiocal.phantom.markers import MarkerView, measured_components
    from cardiocal.phantom.stage import marker_references

    rig = read_cameras(cameras_yaml)
    tracks = read_marker_tracks(tracks_csv, rig)
    references = marker_references(mesh, tracks, rig, settings)
    view = MarkerView.of(rig, settings.marker_camera, settings.marker_depth_axis)
    return references, measured_components(tracks, rig, view, list(settings.marker_ids))


def build_problem(mesh, cases: dict[str, tuple[str, ApexMotionTable]], cameras_yaml, settings, grid: dict[str, list[float]]) -> PhantomProblem:
    """The phantom problem from raw tracks and fitted motions: measures, sweeps, surrogate."""
    trajectories, measured = {}, {}
    for case, (tracks_csv, motion) in sorted(cases.items()):
        references, measured[case] = measured_for_case(mesh, tracks_csv, cameras_yaml, settings)
        trajectories[case] = sweep_case(mesh, motion, references, grid, settings.shear_modulus_kpa, settings.time_step_s, settings.options)
    return PhantomProblem(trajectories, measured)
