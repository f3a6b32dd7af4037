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
  factor (1 + ``scale_error``) (markers 1-4 lie nearer the lens than the calibration target). The
  error scales what the camera sees about its optical axis c, taken through the markers' rest
  centroid (a camera aimed at the phantom): displacements by 1 + s, and the rest positions too, so
  that the stage's marker references p' (cast under the seen rest positions) are not the material
  points p = c + (p' - c) / (1 + s) the camera follows. To first order in the offset, with the
  displacement gradient grad u at p' from the FE run, the camera sees

      (1 + s) u(p) = (1 + s) u(p') - s grad u(p') (p' - c)      (in-plane components of p' - c),

  so the candidate needs no FE solve at another reference.

The FE candidates are evaluated on FE runs at a few parameter values, interpolated in the
parameter for every marker, component and time step (:class:`CaseTrajectories`): the workflow's
runs carry their exact tangent-linear slopes and are placed at the estimates by Gauss-Newton on the
FE model (:mod:`cardiocal.discrepancy.phantom_fe`, cubic Hermite between runs); a Paramspace sweep
(:func:`sweep_case`, rule ``sweep_phantom`` on request) is interpolated monotonically (PCHIP). The
other two candidates act on the baseline run directly.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.interpolate import CubicHermiteSpline, PchipInterpolator

from cardiocal.discrepancy.candidates import Candidate, Parameter, registry
from cardiocal.discrepancy.discovery import DiscoverySettings, Library, Term
from cardiocal.discrepancy.residuals import LowRankModelError, second_difference_noise_sd
from cardiocal.discrepancy.selection import Analysis, ProblemDefaults, Settings, fit
from cardiocal.discrepancy.sweep_store import SweepRun
from cardiocal.discrepancy.verdict import VerdictSettings
from cardiocal.errors import InputError
from cardiocal.fe import NeoHookean, Options, Yeoh
from cardiocal.fe.materials import Material
from cardiocal.imaging.bsdir import COMPONENTS as STRAIN_COMPONENTS
from cardiocal.motion import ApexMotionTable
from cardiocal.phantom.compare import COMPONENT_INDEX
from cardiocal.phantom.drive import BaseSupport
from cardiocal.phantom.markers import MeasuredComponent, model_at_frames, offset_free_residual
from cardiocal.phantom.simulate import simulate_cycle
from cardiocal.units import unit_suffix


@dataclass(frozen=True)
class FECandidate(Candidate):
    """A candidate that changes the FE model itself; its runs come from sweeps and sensitivities
    (:mod:`cardiocal.discrepancy.phantom_fe`)."""

    def physics(self, value: float, shear_modulus_kpa: float) -> tuple[Material, BaseSupport]:
        """(material, base support) of the model with the candidate at ``value``."""
        raise NotImplementedError


@dataclass(frozen=True)
class ObservationCandidate(Candidate):
    """A candidate that changes what the marker camera records of the baseline's motion."""

    def observe(
        self, value: float, track_mm: np.ndarray, time_s: np.ndarray, scale_shift_mm: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """The recorded (track, frame times) of a model track (on the model's times) at the
        frames ``time_s``; ``scale_shift_mm``: the marker's offset from the camera's
        scale centre along the component, at the model's times."""
        raise NotImplementedError


@dataclass(frozen=True)
class BaseCompliance(FECandidate):
    """The base rests on an elastic support k = mu / compliance (compliance 0: fixed)."""

    def physics(self, value: float, shear_modulus_kpa: float) -> tuple[Material, BaseSupport]:
        support = BaseSupport(shear_modulus_kpa / value) if value > 0 else BaseSupport()
        return NeoHookean(shear_modulus_kpa), support


@dataclass(frozen=True)
class MaterialStiffening(FECandidate):
    """Yeoh W = C1 (I1 - 3) + C2 (I1 - 3)^2 with C1 = mu / 2 and C2 = stiffening C1."""

    def physics(self, value: float, shear_modulus_kpa: float) -> tuple[Material, BaseSupport]:
        return Yeoh(0.5 * shear_modulus_kpa, 0.5 * value * shear_modulus_kpa, 0.0), BaseSupport()


@dataclass(frozen=True)
class MarkerTimeOffset(ObservationCandidate):
    """The camera's stamp is the true time plus a delay: the frame stamped t shows t - delay."""

    def observe(self, value, track_mm, time_s, scale_shift_mm):
        return track_mm, time_s - value


@dataclass(frozen=True)
class CameraScale(ObservationCandidate):
    """A relative error e of the mm-per-pixel scale: the recorded displacement is (1 + e) times
    the true one, plus e times the marker's offset from the scale centre."""

    def observe(self, value, track_mm, time_s, scale_shift_mm):
        return (1.0 + value) * track_mm + value * scale_shift_mm, time_s


CANDIDATES = registry(
    BaseCompliance(
        "base_compliance",
        "the base plane is not fixed but rests on an "
        "elastic support of stiffness k = mu / compliance",
        (Parameter("compliance_mm", "mm", 0.0, 30.0, 0.0, 2.0),),
    ),
    MaterialStiffening(
        "material_stiffening",
        "the hydrogel stiffens with strain beyond neo-Hookean (Yeoh C2 / C1)",
        (Parameter("stiffening", "1", 0.0, 2.0, 0.0, 0.2),),
    ),
    MarkerTimeOffset(
        "marker_time_offset",
        "the marker camera's time stamps are late against the drive (stamp = true time + delay)",
        (Parameter("delay_s", "s", -0.05, 0.05, 0.0, 0.005),),
    ),
    CameraScale(
        "camera_scale",
        "the marker camera's mm-per-pixel scale at the markers' depth is off",
        (Parameter("scale_error", "1", -0.1, 0.1, 0.0, 0.01),),
    ),
)

#: candidates that need FE solves (a surrogate over a sweep); the others transform the baseline
FE_CANDIDATES = tuple(name for name, c in CANDIDATES.items() if isinstance(c, FECandidate))


def phantom_candidates(
    names: Sequence[str] | None = None, source: str | None = None
) -> dict[str, Candidate]:
    """The candidates of config ``discrepancy_phantom.candidates`` (None: all of
    :data:`CANDIDATES`)."""
    if names is None:
        return dict(CANDIDATES)
    names = list(names)
    if not names or len(set(names)) != len(names) or set(names) - set(CANDIDATES):
        raise InputError(
            source,
            "discrepancy_phantom.candidates",
            f"expected a non-empty list of distinct names among {sorted(CANDIDATES)}, got {names}",
        )
    return {name: CANDIDATES[name] for name in names}


@dataclass(frozen=True)
class CaseTrajectories:
    """Simulated marker displacement of one case on the FE time steps, for every solved value.

    ``displacement_mm[name]`` has shape (n_values, n_steps, n_markers, 3), ordered like
    ``values[name]``; the baseline is ``values[name][0] == 0`` for every FE candidate (and
    ``baseline_mm``, which is all there is when no FE candidate is analysed).
    ``slope_mm[name]`` (same shape, mm per unit of the parameter), when given, holds the exact
    tangent-linear slopes of the runs (:mod:`cardiocal.discrepancy.phantom_fe`); without it the
    values are a sweep. ``reference_mm`` (n_markers, 3) are the markers' reference positions of
    the runs and ``gradient`` (n_steps, n_markers, 3, 3) the baseline's displacement gradient
    du_i/dX_j there.
    """

    time_s: np.ndarray
    marker_ids: tuple[int, ...]
    values: dict[str, np.ndarray]
    displacement_mm: dict[str, np.ndarray]
    reference_mm: np.ndarray
    gradient: np.ndarray
    slope_mm: dict[str, np.ndarray] | None = None
    #: (n_steps, n_markers, 3) the baseline run (None: the first candidate's run at 0)
    baseline_mm: np.ndarray | None = None
    #: the tagged-MRI sectors whose FE strains the runs carry
    #: (:mod:`cardiocal.imaging.strain_store`)
    sector_names: tuple[str, ...] = ()
    #: candidate -> (n_values, n_steps, n_sectors, 3) the sector means of Err, Ezz, Erz
    #: (:data:`cardiocal.imaging.bsdir.COMPONENTS`) of every run, like ``displacement_mm``
    strain: dict[str, np.ndarray] | None = None
    #: their exact slopes in the parameter (:func:`cardiocal.imaging.bsdir.sector_strain_at_steps`)
    strain_slope: dict[str, np.ndarray] | None = None
    #: (n_steps, n_sectors, 3) the baseline run's sector strains
    baseline_strain: np.ndarray | None = None
    #: source -> (n_steps, n_markers, 3) a shape of the baseline markers' model error (mm):
    #: "mesh", the discretisation error (:func:`cardiocal.discrepancy.phantom_fe.richardson_error`),
    #: "geometry", the change on the stage's geometry moved as a segmentation error would
    #: (:class:`cardiocal.discrepancy.phantom_fe.GeometryError`); empty: none estimated
    model_error_mm: dict[str, np.ndarray] = dataclasses.field(default_factory=dict)
    #: source -> (n_steps, n_sectors, 3) the same of the sector strains, and "registration", the
    #: registration's own error (:mod:`cardiocal.imaging.registration_error`)
    strain_model_error: dict[str, np.ndarray] = dataclasses.field(default_factory=dict)

    def at(self, candidate: str | None, value: float) -> np.ndarray:
        """(n_steps, n_markers, 3) at ``value`` of an FE candidate: with slopes, the cubic Hermite
        interpolant of the runs and their slopes, continued linearly (the end run's tangent) beyond
        the runs; a sweep, PCHIP in the parameter, clipped to the swept range."""
        return _interpolated(
            self.values, self.displacement_mm, self.slope_mm, self.baseline_mm, candidate, value
        )

    def strain_at(self, candidate: str | None, value: float) -> np.ndarray:
        """(n_steps, n_sectors, 3) sector strains at ``value`` of an FE candidate, interpolated
        like :meth:`at`."""
        if self.strain is None:
            raise ValueError("these runs carry no sector strains")
        return _interpolated(
            self.values, self.strain, self.strain_slope, self.baseline_strain, candidate, value
        )

    def with_run(
        self,
        candidate: str,
        value: float,
        displacement_mm: np.ndarray,
        slope_mm: np.ndarray,
        strain: np.ndarray | None = None,
        strain_slope: np.ndarray | None = None,
    ) -> CaseTrajectories:
        """A copy with the run of ``candidate`` at ``value`` and its slope added (Hermite form),
        with its sector strains and their slope when the runs carry strains."""
        if self.slope_mm is None:
            raise ValueError("runs with slopes can only be added to trajectories with slopes")
        if (self.strain is None) != (strain is None):
            raise ValueError("a run must carry sector strains exactly when the trajectories do")
        grid = np.append(self.values[candidate], value)
        order = np.argsort(grid)

        def added(stacks: dict[str, np.ndarray], run: np.ndarray) -> dict[str, np.ndarray]:
            return {**stacks, candidate: np.concatenate([stacks[candidate], run[None]])[order]}

        changes: dict[str, Any]
        changes = {
            "values": {**self.values, candidate: grid[order]},
            "displacement_mm": added(self.displacement_mm, displacement_mm),
            "slope_mm": added(self.slope_mm, slope_mm),
        }
        if strain is not None:
            assert (
                self.strain is not None
                and self.strain_slope is not None
                and strain_slope is not None
            )
            changes |= {
                "strain": added(self.strain, strain),
                "strain_slope": added(self.strain_slope, strain_slope),
            }
        return dataclasses.replace(self, **changes)


def _interpolated(
    values: dict[str, np.ndarray],
    stacks: dict[str, np.ndarray],
    slopes: dict[str, np.ndarray] | None,
    baseline: np.ndarray | None,
    candidate: str | None,
    value: float,
) -> np.ndarray:
    """One quantity of the runs at ``value`` of ``candidate`` (None: the baseline):
    :meth:`CaseTrajectories.at`."""
    if candidate is None:
        return baseline if baseline is not None else next(iter(stacks.values()))[0]
    grid, stack = values[candidate], stacks[candidate]
    if slopes is None:
        return PchipInterpolator(grid, stack, axis=0, extrapolate=False)(
            np.clip(value, grid[0], grid[-1])
        )
    slope = slopes[candidate]
    if grid.size == 1 or not grid[0] <= value <= grid[-1]:
        end = 0 if value < grid[0] else grid.size - 1
        return stack[end] + slope[end] * (value - grid[end])
    return CubicHermiteSpline(grid, stack, slope, axis=0)(value)


@dataclass(frozen=True)
class MeasuredStrain:
    """One sector-mean strain component of one case from the tagged MRI (the registration,
    :mod:`cardiocal.imaging.strain_store`), on the frames after the registration's reference."""

    sector: str
    component: str  # "Err", "Ezz" or "Erz"
    time_s: np.ndarray
    strain: np.ndarray

    @property
    def name(self) -> str:
        return f"sector{self.sector}_{self.component}"


@dataclass(frozen=True)
class StrainWitness:
    """Which tagged-MRI sector strains the phantom family fits beside the markers (config
    ``discrepancy_phantom.strain_witness``): the components (none: the markers alone), and the
    last frame time (s) kept (the tags fade with T1, and late frames stop determining the
    registration)."""

    components: tuple[str, ...] = ()
    last_frame_s: float = float("inf")

    #: fewest frames a series keeps: its noise SD comes from the median of its second differences
    MIN_FRAMES = 5

    @classmethod
    def from_config(cls, section: Mapping, source: str | None = None) -> StrainWitness:
        components = tuple(section["components"])
        last = float(section["last_frame_s"])
        if (
            set(components) - set(STRAIN_COMPONENTS)
            or len(set(components)) != len(components)
            or not last > 0
        ):
            raise InputError(
                source,
                "discrepancy_phantom.strain_witness",
                "expected distinct components among "
                f"{list(STRAIN_COMPONENTS)} and last_frame_s > 0, got {dict(section)}",
            )
        return cls(components, last)

    def measured(
        self,
        strains,
        source: str | None = None,
        cycle_start_s: float = 0.0,
        cycle_end_s: float = float("inf"),
    ) -> list[MeasuredStrain]:
        """The kept series of one case's :class:`~cardiocal.imaging.strain_store.SectorStrains`
        (read from ``source``): every sector, the configured components, frames 1 onwards up to
        ``last_frame_s``. Frame 0 is the registration's reference, zero by construction, and must
        be the case's rest state at ``cycle_start_s``; a kept frame after ``cycle_end_s`` (s), fewer
        than :attr:`MIN_FRAMES` frames, or a series without noise in its second differences (no
        weight can be given to it) is refused."""
        slack = 1e-9  # s: round-off of frame times such as 19 * 0.05
        if abs(strains.time_s[0] - cycle_start_s) > slack:
            raise InputError(
                source,
                "time_s",
                f"the reference frame is at {strains.time_s[0]:g} s, not "
                f"at the case's rest state, {cycle_start_s:g} s",
            )
        frames = (np.arange(strains.time_s.size) > 0) & (
            strains.time_s <= self.last_frame_s + slack
        )
        late = strains.time_s[frames] > cycle_end_s + slack
        if np.any(late):
            raise InputError(
                source,
                "time_s",
                f"frame time {strains.time_s[frames][late][0]:g} s after the end of the case's "
                f"cycle, {cycle_end_s:g} s (a strain file of another case, or times in ms?)",
            )
        if frames.sum() < self.MIN_FRAMES:
            raise InputError(
                source,
                "time_s",
                f"{frames.sum()} frames after the reference up to last_frame_s = "
                f"{self.last_frame_s:g} s; at least {self.MIN_FRAMES} are needed",
            )
        series = [
            MeasuredStrain(
                sector, component, strains.time_s[frames], strains.bsdir[sector][component][frames]
            )
            for sector in sorted(strains.bsdir)
            for component in self.components
        ]
        for s in series:
            if (
                not second_difference_noise_sd(s.strain) > 1e-9
            ):  # round-off: a smooth or constant series
                raise InputError(
                    source,
                    f"bsdir/{s.sector}/{s.component}",
                    "no noise in its second differences: its weight in the fit would be infinite",
                )
        return series


class PhantomProblem(ProblemDefaults):
    """:class:`~cardiocal.discrepancy.selection.DiscrepancyProblem` of the phantom markers and,
    when given, the tagged-MRI sector strains (``measured_strain``: case -> its series).

    Every series has its own noise SD from its second differences
    (:func:`~cardiocal.discrepancy.residuals.second_difference_noise_sd`). A marker series carries
    one offset (its unknown rest position); a strain series none (the registration's reference
    frame is the FE's rest state). The strains are on the scanner's clock and scale, so
    ``marker_time_offset`` and ``camera_scale`` leave them as the baseline has them. When the
    runs carry shapes of the baseline's model error (``model_error_mm``, ``strain_model_error``:
    its mesh, its geometry), each series' residual is whitened against its noise and those shapes
    of unknown amplitudes (:class:`~cardiocal.discrepancy.residuals.LowRankModelError`; a marker's
    without their means, like its residual): the fit cannot lean on what the stage's mesh and
    geometry are known to get wrong."""

    base_parameters: tuple[Parameter, ...] = ()

    def __init__(
        self,
        trajectories: dict[str, CaseTrajectories],
        measured: dict[str, list[MeasuredComponent]],
        candidates: dict[str, Candidate] | None = None,
        measured_strain: dict[str, list[MeasuredStrain]] | None = None,
    ):
        self.trajectories = trajectories
        self.measured = measured
        self.measured_strain = measured_strain or {}
        self.candidates = dict(CANDIDATES) if candidates is None else candidates
        self.conditions = tuple(sorted(measured))
        if set(self.measured_strain) - set(self.conditions):
            raise ValueError(
                "strains of cases "
                f"{sorted(set(self.measured_strain) - set(self.conditions))} without markers"
            )
        for case, strains in self.measured_strain.items():
            missing = {s.sector for s in strains} - set(trajectories[case].sector_names)
            if trajectories[case].strain is None or missing:
                raise ValueError(
                    f"case {case}: the runs carry no strains of sectors {sorted(missing) or 'any'}"
                )
        self.folds = (
            tuple(((c,), tuple(o for o in self.conditions if o != c)) for c in self.conditions)
            if len(self.conditions) > 1
            else ((self.conditions, self.conditions),)
        )
        self.noise_sd = {
            f"{case}/{m.name}": second_difference_noise_sd(m.position_mm)
            for case, ms in measured.items()
            for m in ms
        }
        self.nuisance_parameters = len(self.noise_sd)
        self.noise_sd |= {
            f"{case}/{s.name}": second_difference_noise_sd(s.strain)
            for case, ss in self.measured_strain.items()
            for s in ss
        }
        self.model_error = {
            name: LowRankModelError.of(errors, self.noise_sd[name])
            for name, errors in self._model_errors_at_frames().items()
        }
        self.scale_shift_mm = {case: self._scale_shift_mm(case) for case in self.conditions}

    def _model_errors_at_frames(self) -> dict[str, np.ndarray]:
        """Series -> (k, n_frames) the shapes of its baseline's model error at its frames (a
        marker's without their means), for the cases whose runs carry them."""

        def at_frames(errors: dict[str, np.ndarray], row: int, axis: int, frames_s) -> np.ndarray:
            return np.stack(
                [model_at_frames(traj.time_s, e[:, row, axis], frames_s) for e in errors.values()]
            )

        out = {}
        for case, traj in self.trajectories.items():
            if traj.model_error_mm and case in self.measured:
                for m in self.measured[case]:
                    shapes = at_frames(
                        traj.model_error_mm,
                        traj.marker_ids.index(m.marker),
                        COMPONENT_INDEX[m.component],
                        m.time_s,
                    )
                    out[f"{case}/{m.name}"] = shapes - shapes.mean(axis=1, keepdims=True)
            if traj.strain_model_error:
                for s in self.measured_strain.get(case, []):
                    out[f"{case}/{s.name}"] = at_frames(
                        traj.strain_model_error,
                        traj.sector_names.index(s.sector),
                        STRAIN_COMPONENTS.index(s.component),
                        s.time_s,
                    )
        return out

    def without_strains(self) -> PhantomProblem:
        """The same problem on the markers alone (what the strains add: the intervals' widths)."""
        return PhantomProblem(self.trajectories, self.measured, self.candidates)

    def _scale_shift_mm(self, case: str) -> dict[str, np.ndarray]:
        """Per measured series, -grad u(p') (p' - c) of its component (n_steps,) (module docstring,
        ``camera_scale``): c the rest centroid of the run's markers, p' - c in the components the
        marker camera sees (those measured in the case)."""
        traj = self.trajectories[case]
        in_plane = sorted({COMPONENT_INDEX[m.component] for m in self.measured[case]})
        lever = np.zeros_like(traj.reference_mm)
        lever[:, in_plane] = traj.reference_mm[:, in_plane] - traj.reference_mm[:, in_plane].mean(
            axis=0
        )
        shift = {}
        for m in self.measured[case]:
            row = traj.marker_ids.index(m.marker)
            shift[m.name] = -traj.gradient[:, row, COMPONENT_INDEX[m.component], :] @ lever[row]
        return shift

    @property
    def witness_kind(self) -> str:
        kind = "markers and strain sectors" if self.measured_strain else "markers"
        if not self.model_error:
            return kind
        sources = sorted(  # the registration's noise draws "registration_<k>" are one source
            {
                source.split("_")[0]
                for t in self.trajectories.values()
                for source in [*t.model_error_mm, *t.strain_model_error]
            }
        )
        return f"{kind} (each with its {' and '.join(sources)} error)"

    def witness(self, series: str) -> str:
        """A series' marker or strain sector ("A/marker1_w" -> "marker1", "B/sectorA_Ezz" ->
        "sectorA"): every component of a marker (or a sector) in every case shares its model error
        (its place on the mesh, the geometry near it)."""
        return series.split("/", 1)[1].rsplit("_", 1)[0]

    def residuals(self, base, candidate, extension, conditions):
        value = float(extension[0]) if candidate else 0.0
        in_model = candidate.name if isinstance(candidate, FECandidate) else None
        series = {}
        for case in conditions:
            traj = self.trajectories[case]
            displacement = traj.at(in_model, value)
            for m in self.measured[case]:
                track = displacement[
                    :, traj.marker_ids.index(m.marker), COMPONENT_INDEX[m.component]
                ]
                frame_time = m.time_s
                if isinstance(candidate, ObservationCandidate):
                    track, frame_time = candidate.observe(
                        value, track, m.time_s, self.scale_shift_mm[case][m.name]
                    )
                model = model_at_frames(traj.time_s, track, frame_time)
                series[f"{case}/{m.name}"] = self._whitened(
                    f"{case}/{m.name}", offset_free_residual(model, m.position_mm)
                )
            if case in self.measured_strain:
                strain = traj.strain_at(in_model, value)
                for s in self.measured_strain[case]:
                    track = strain[
                        :, traj.sector_names.index(s.sector), STRAIN_COMPONENTS.index(s.component)
                    ]
                    series[f"{case}/{s.name}"] = self._whitened(
                        f"{case}/{s.name}", model_at_frames(traj.time_s, track, s.time_s) - s.strain
                    )
        return series

    def _whitened(self, name: str, residual: np.ndarray) -> np.ndarray:
        """A series' residual whitened against its model error shapes (class docstring), if any."""
        error = self.model_error.get(name)
        return residual if error is None else error.projected(residual)


def marker_jackknife(
    problem: PhantomProblem, analysis: Analysis, settings: Settings
) -> dict | None:
    """Leave-one-marker-out refits of the named extension: which marker disagrees, and by how much.

    The extension is refitted g times, each time without every series (all components, all cases)
    of one of the g markers, from the all-marker optimum; with theta_(i) the parameter without
    marker i and theta_(.) their mean, the jackknife standard error is (Efron & Tibshirani 1993,
    An Introduction to the Bootstrap, eq. 11.5)

        se_jack = sqrt((g - 1) / g * sum_i (theta_(i) - theta_(.))^2).

    A model-structure error that differs between markers (the mesh from a segmentation, the shape
    near the driven apex rim) makes them disagree about the parameter: their theta_(i) stand
    apart and se_jack grows, while the noise-only error stays at the noise's size. The stated
    interval is the fit's (:func:`cardiocal.discrepancy.selection.witness_covariance` with the
    markers as witnesses, its first-order equivalent); this names the marker that stands apart.
    None if no cause is named, or with fewer than three markers.
    """
    if analysis.extended is None:
        return None
    markers = sorted({m.marker for components in problem.measured.values() for m in components})
    if len(markers) < 3:
        return None
    candidate = problem.candidates[analysis.cause]
    (parameter,) = analysis.extension_parameters()
    left_out = {}
    for marker in markers:
        kept = {
            case: [m for m in components if m.marker != marker]
            for case, components in problem.measured.items()
        }
        without = PhantomProblem(
            problem.trajectories, kept, problem.candidates, problem.measured_strain
        )
        left_out[f"marker{marker}"] = float(
            fit(without, candidate, without.conditions, settings, analysis.extended.values).values[
                -1
            ]
        )
    theta = np.array(list(left_out.values()))
    se_jack = float(np.sqrt((theta.size - 1) / theta.size * np.sum((theta - theta.mean()) ** 2)))
    apart = max(left_out, key=lambda name: abs(left_out[name] - theta.mean()))
    return {
        "parameter": parameter["name"],
        "units": parameter["units"],
        "left_out": left_out,
        "most_apart": apart,
        "jackknife_se": se_jack,
        "statistical_se": parameter["standard_error"],
    }


def analysis_settings(section: Mapping, source: str | None = None) -> Settings:
    """The method's settings from config ``discrepancy_phantom`` (the schema checks
    types and ranges)."""
    return Settings(
        significance=float(section["significance"]),
        fit_top=int(section["fit_top"]),
        bootstrap_samples=int(section["bootstrap_samples"]),
        seed=int(section["seed"]),
        min_gain_percent=float(section["min_gain_percent"]),
        parameter_error=str(section.get("parameter_error", "refit")),
        verdict=VerdictSettings.from_config(section, "discrepancy_phantom", source),
        discovery=DiscoverySettings.from_config(section, "discrepancy_phantom", source),
    )


def discovery_library(problem: PhantomProblem, series: Mapping[str, np.ndarray]) -> Library:
    """The phantom's library of correction terms (:mod:`cardiocal.discrepancy.discovery`), one set
    of coefficients per marker component shared by the cases, on the model track x(t) of the
    component (measured + residual, the series' unknown offset removed by centring every term): the
    track itself (a scale error), its velocity and acceleration (a lag, an inertia), the time
    (a drift), the time times the track (an amplitude rundown), and the other in-plane component's
    track (a rotated camera mixes them). The terms correct the markers only: a strain series'
    rows are zero."""
    keys = sorted({m.name for ms in problem.measured.values() for m in ms})
    kinds = (
        ("track", "times its own model track (a scale error)", "1"),
        ("velocity", "times its model velocity (a lag or lead)", "s"),
        ("acceleration", "times its model acceleration", "s^2"),
        ("time", "growing in time (a drift)", "mm/s"),
        ("time x track", "times the time and its model track (an amplitude rundown)", "1/s"),
        (
            "other component",
            "times the model track of the other in-plane component (a rotated camera)",
            "1",
        ),
    )
    terms = tuple(
        Term(
            f"{key} {kind}",
            f"{key.replace('marker', 'marker ').replace('_', ' ')}: a correction {words}",
            units,
        )
        for key in keys
        for kind, words, units in kinds
    )
    values, condition = {}, {}
    for case, components in problem.measured.items():
        track = {m.name: (m.time_s, m.position_mm + series[f"{case}/{m.name}"]) for m in components}
        for m in components:
            time_s, x = track[m.name]
            others = [
                name for name in track if name.startswith(f"marker{m.marker}_") and name != m.name
            ]
            other = np.interp(time_s, *track[others[0]]) if others else np.zeros_like(x)
            velocity = np.gradient(x, time_s)
            columns = np.column_stack(
                [x, velocity, np.gradient(velocity, time_s), time_s, time_s * x, other]
            )
            block = np.zeros((time_s.size, len(terms)))
            start = keys.index(m.name) * len(kinds)
            block[:, start : start + len(kinds)] = columns - columns.mean(axis=0)
            values[f"{case}/{m.name}"] = block
            condition[f"{case}/{m.name}"] = case
    for case, strains in problem.measured_strain.items():
        for s in strains:
            values[f"{case}/{s.name}"] = np.zeros((s.time_s.size, len(terms)))
            condition[f"{case}/{s.name}"] = case
    return Library(terms, values, condition)


def physics(candidate: str | None, value: float, shear_modulus_kpa: float):
    """(material, base support) of the baseline (``candidate`` None: neo-Hookean, base fixed) or
    of the FE candidate of that name at ``value`` (:meth:`FECandidate.physics`)."""
    if candidate is None:
        return NeoHookean(shear_modulus_kpa), BaseSupport()
    extension = CANDIDATES[candidate]
    if not isinstance(extension, FECandidate):
        raise ValueError(f"{candidate!r} is not an FE candidate (those are {FE_CANDIDATES})")
    return extension.physics(value, shear_modulus_kpa)


def simulate_variant(
    mesh,
    motion: ApexMotionTable,
    references: dict[int, np.ndarray],
    candidate: str | None,
    value: float,
    shear_modulus_kpa: float,
    step_s: float,
    options: Options = Options(),
    apex_stiffness_kpa_per_mm: float | None = None,
):
    """One cycle of the baseline (``candidate=None``) or of an FE candidate at ``value``, the apex
    bond rigid or compliant of ``apex_stiffness_kpa_per_mm`` (config ``phantom_fe``)."""
    material, base = physics(candidate, value, shear_modulus_kpa)
    return simulate_cycle(
        mesh,
        material,
        motion,
        base,
        references,
        step_s,
        options,
        apex_stiffness_kpa_per_mm=apex_stiffness_kpa_per_mm,
    )


def trajectories_from_runs(
    baseline, variants: dict[str, dict[float, np.ndarray]]
) -> CaseTrajectories:
    """Assemble the surrogate of one case from the baseline run and the swept variants
    ({candidate: {value: marker displacement (n_steps, n_markers, 3)}})."""
    values, stacks = {}, {}
    for name in FE_CANDIDATES:
        runs = {0.0: baseline.marker_displacement_mm, **variants.get(name, {})}
        grid = np.array(sorted(runs))
        values[name], stacks[name] = grid, np.stack([runs[v] for v in grid])
    return CaseTrajectories(
        baseline.time_s,
        baseline.marker_ids,
        values,
        stacks,
        np.asarray(baseline.marker_reference_mm),
        np.asarray(baseline.marker_displacement_gradient),
    )


def sweep_case(
    mesh,
    motion: ApexMotionTable,
    references: dict[int, np.ndarray],
    grid: dict[str, list[float]],
    shear_modulus_kpa: float,
    step_s: float,
    options: Options = Options(),
    apex_stiffness_kpa_per_mm: float | None = None,
) -> CaseTrajectories:
    """Simulate the baseline once and each FE candidate at its grid values (module docstring)."""
    baseline = simulate_variant(
        mesh,
        motion,
        references,
        None,
        0.0,
        shear_modulus_kpa,
        step_s,
        options,
        apex_stiffness_kpa_per_mm,
    )
    variants = {
        name: {
            float(v): simulate_variant(
                mesh,
                motion,
                references,
                name,
                float(v),
                shear_modulus_kpa,
                step_s,
                options,
                apex_stiffness_kpa_per_mm,
            ).marker_displacement_mm
            for v in grid[name]
            if float(v) != 0.0
        }
        for name in FE_CANDIDATES
    }
    return trajectories_from_runs(baseline, variants)


def measured_for_case(mesh, screened, settings) -> tuple[dict[int, np.ndarray], list]:
    """(marker references on ``mesh``, measured components) of one case's screened markers
    (:class:`cardiocal.phantom.markers.ScreenedMarkers`)."""
    from cardiocal.phantom.stage import marker_references

    return marker_references(mesh, screened, settings), screened.components()


def sweep_point(
    mesh,
    motion_h5,
    screened,
    settings,
    candidate: str,
    value: float,
    step_s: float,
) -> SweepRun:
    """One sweep run (rule ``sweep_phantom``): the FE model with ``candidate`` ('baseline' for
    none) at ``value``, its markers' trajectories."""
    from cardiocal.motion import read_apex_motion

    references, _ = measured_for_case(mesh, screened, settings)
    name = None if candidate == "baseline" else candidate
    if name is not None and name not in FE_CANDIDATES:
        raise ValueError(
            f"sweep candidate must be 'baseline' or one of {FE_CANDIDATES}, got {candidate!r}"
        )
    run = simulate_variant(
        mesh,
        read_apex_motion(motion_h5),
        references,
        name,
        value,
        settings.shear_modulus_kpa,
        step_s,
        settings.options,
        settings.apex_attachment_stiffness_kpa_per_mm,
    )
    return SweepRun(candidate, value, run)


def read_sweep(paths) -> CaseTrajectories:
    """The surrogate of one case from its sweep files (:class:`SweepRun`; one must be the
    baseline)."""
    baseline = None
    variants: dict[str, dict[float, np.ndarray]] = {}
    for path in paths:
        swept = SweepRun.read(path)
        if swept.candidate == "baseline":
            baseline = swept.run
        else:
            variants.setdefault(swept.candidate, {})[swept.value] = swept.run.marker_displacement_mm
    if baseline is None:
        raise ValueError("the sweep has no baseline run")
    return trajectories_from_runs(baseline, variants)


def folds_sentence(folds: dict[str, dict | None] | None) -> str:
    """The sentence on the baseline cycles' folded elements ({case:
    :func:`cardiocal.discrepancy.phantom_fe.baseline_folds`}), empty when none folds: where the
    worst fold is (at the apex rim, where the bond's strain concentrates, or elsewhere), and that
    the misfit near it is partly numerical."""
    folded = {case: f for case, f in (folds or {}).items() if f and f["folded_steps"]}
    if not folded:
        return ""
    case, worst = min(folded.items(), key=lambda item: item[1]["min_node_jacobian"])
    where = "at the apex rim, " if worst.get("on_apex_rim") else ""
    return (
        " The baseline's own cycle folds an element "
        f"{where}{worst['nearest_marker_distance_mm']:.0f} mm from marker "
        f"{worst['nearest_marker']} (J = {worst['min_node_jacobian']:.2f} at a node at t = "
        f"{worst['time_s']:.2f} s in case {case}, in {worst['folded_steps']} of its "
        f"{worst['steps']} steps): the misfit near it is partly the model's numerics."
    )


def sentence(
    analysis: Analysis,
    shear_modulus_kpa: float,
    w_underestimate_mm: dict[str, float],
    jackknife: dict | None = None,
    folds: dict | None = None,
) -> str:
    """One sentence a reader can quote: what is wrong (the baseline's w at its extreme, per marker,
    averaged over the cases), the verdict in words (:meth:`Analysis.verdict_words`), and for a
    named or partial cause its parameter with its 95 % interval (the markers as witnesses of model
    error: :func:`cardiocal.discrepancy.selection.witness_covariance`), the marker that disagrees
    most (:func:`marker_jackknife`) and the held-out gain; then, if the baseline's cycle folds an
    element, where (:func:`folds_sentence` of ``folds``)."""
    return _verdict_sentence(
        analysis, shear_modulus_kpa, w_underestimate_mm, jackknife
    ) + folds_sentence(folds)


def _verdict_sentence(
    analysis: Analysis,
    shear_modulus_kpa: float,
    w_underestimate_mm: dict[str, float],
    jackknife: dict | None,
) -> str:
    """:func:`sentence` without its folds."""
    worst = sorted(w_underestimate_mm.items(), key=lambda item: -abs(item[1]))[:2]
    wrong = ", ".join(f"{abs(v):.2f} mm at {k.replace('marker', 'marker ')}" for k, v in worst)
    direction = "under-estimates" if np.mean([v for _, v in worst]) > 0 else "over-estimates"
    what = (
        f"The fixed-base neo-Hookean model {direction} |w| at peak "
        f"extension by {wrong}; {analysis.verdict_words()}"
    )
    if analysis.extended is None:
        return what + "."
    (parameter,) = analysis.extension_parameters()
    assert analysis.gain_ci95 is not None
    low, high = analysis.gain_ci95
    value, units = parameter["value"], unit_suffix(parameter["units"])
    low_v, high_v = parameter["ci95"]
    detail = (
        f"{parameter['name']} = {value:.3g}{units}, 95 % interval {low_v:.3g} to "
        f"{high_v:.3g}{units} ({analysis.extended.uncertainty_label}; "
        f"noise only +- {parameter['standard_error']:.2g}{units})"
    )
    if jackknife is not None:
        apart = jackknife["most_apart"]
        detail += (
            f"; the markers disagree: without {apart.replace('marker', 'marker ')} "
            f"it is {jackknife['left_out'][apart]:.3g}{units}"
        )
    if analysis.cause == "base_compliance":
        stiffest = (
            f"{shear_modulus_kpa / low_v:.3g} kPa/mm" if low_v > 0 else "infinity (a fixed base)"
        )
        detail += (
            f"; i.e. a support stiffness k = {shear_modulus_kpa / value:.3g} "
            f"kPa/mm at mu = {shear_modulus_kpa:g} kPa (95 %: "
            f"{shear_modulus_kpa / high_v:.3g} kPa/mm to {stiffest})"
        )
    return (
        f"{what}; {analysis.cause.replace('_', ' ')} means that "
        f"{CANDIDATES[analysis.cause].meaning}: {detail}; "
        "modelling it cuts the held-out marker error beyond the "
        f"parameters' error by {analysis.gain_percent:.0f} % (95 % CI {low:.0f} to {high:.0f} %)."
    )


def strain_contribution(
    with_strains: Analysis, markers_only: Analysis, problem: PhantomProblem
) -> dict:
    """What the tagged-MRI strains add: the strain series and their noise SDs, both analyses'
    verdicts, and for every candidate fitted in both its parameter, 95 % interval, the interval's
    width and its noise-only and witness standard errors with the strains and on the markers alone
    (``width_ratio`` < 1: the strains narrow the interval; part of that is Student's t of more
    witnesses, ``standard_error_ratio`` < 1 is the information they add)."""

    def fitted(analysis: Analysis) -> dict[str, dict]:
        return {
            e["name"]: e["parameters"][0]
            for e in analysis.ranking
            if e.get("fitted") and e.get("parameters")
        }

    both, alone = fitted(with_strains), fitted(markers_only)
    candidates = {}
    for name in (n for n in both if n in alone):
        rows = {
            label: {
                "value": p["value"],
                "ci95": list(p["ci95"]),
                "width": p["ci95"][1] - p["ci95"][0],
                "standard_error": p["standard_error"],
                "model_error_standard_error": p.get("model_error_standard_error"),
            }
            for label, p in (("with_strains", both[name]), ("markers_only", alone[name]))
        }
        width = rows["markers_only"]["width"]
        se = rows["markers_only"]["standard_error"]
        candidates[name] = {
            "parameter": both[name]["name"],
            "units": both[name]["units"],
            **rows,
            "width_ratio": rows["with_strains"]["width"] / width if width > 0 else None,
            "standard_error_ratio": rows["with_strains"]["standard_error"] / se if se > 0 else None,
        }
    strain_series = sorted(
        f"{case}/{s.name}" for case, ss in problem.measured_strain.items() for s in ss
    )
    return {
        "series": strain_series,
        "noise_sd": {name: problem.noise_sd[name] for name in strain_series},
        "verdict_with_strains": with_strains.verdict,
        "verdict_markers_only": markers_only.verdict,
        "cause_with_strains": with_strains.cause,
        "cause_markers_only": markers_only.cause,
        "candidates": candidates,
    }


def strain_sentence(contribution: dict | None, candidate: str | None) -> str:
    """The clause on what the strains add to ``candidate``'s interval (empty without strains, or
    when the candidate was not fitted in both analyses)."""
    row = (contribution or {}).get("candidates", {}).get(candidate)
    if row is None:
        return ""
    assert contribution is not None
    (low, high), (low0, high0) = row["with_strains"]["ci95"], row["markers_only"]["ci95"]
    units = unit_suffix(row["units"])
    change = "narrow" if row["with_strains"]["width"] < row["markers_only"]["width"] else "widen"
    return (
        f" The {len(contribution['series'])} tagged-MRI strain series "
        f"{change} the 95 % interval of {row['parameter']} from {low0:.3g} to "
        f"{high0:.3g}{units} (markers alone) to {low:.3g} to {high:.3g}{units}"
        + (
            ""
            if contribution["verdict_with_strains"] == contribution["verdict_markers_only"]
            else f"; on the markers alone the verdict is {contribution['verdict_markers_only']}"
        )
        + "."
    )
