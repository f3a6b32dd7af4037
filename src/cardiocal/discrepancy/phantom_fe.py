"""The phantom's FE candidates on the FE model itself: runs with exact slopes, refined
at the estimates.

Each case's model of an FE candidate of parameter theta (``base_compliance``: c = mu / k in mm;
``material_stiffening``: Yeoh's C2 / C1) is the markers' displacement U(theta) over the cycle. It
is known exactly at the solved values theta_i (the runs), together with its tangent-linear slope
dU/dtheta there (:func:`cardiocal.fe.sensitivities`; at c = 0, where no derivative in k exists,
the fixed base's flexibility sensitivity over mu, :func:`cardiocal.fe.flexibility_sensitivity`).
Between the runs U is the cubic Hermite interpolant of the runs and their slopes (error O(h^4) in
the spacing h); beyond them, the end run's tangent
(:meth:`cardiocal.discrepancy.phantom.CaseTrajectories.at`).

The start is the baseline alone: one solve and one slope solve per candidate a case, so that the
score tests (:func:`cardiocal.discrepancy.selection.score_test`) use the exact derivatives at
theta = 0 and the first fit of an FE candidate is its Gauss-Newton step from the baseline. The
method (:func:`cardiocal.discrepancy.selection.analyse`) then runs on that model; each fitted FE
candidate whose whole-data estimate lies further than ``tolerance_se`` of its standard errors from
every run is solved there, warm-started from the nearest run, and the method is run again, until
every fitted estimate sits on a run (or the candidate has ``max_runs`` runs beyond the baseline):
Gauss-Newton on the FE model, re-solving only at accepted iterates. The held-out folds' and the
marker jackknife's refits are evaluated on the interpolant between the runs.

The stage's mesh and geometry are model errors of their own: a coarser mesh is stiffer, and a fit
makes up for that with whatever parameter softens the model (a clean case's compliance comes out
above 0); a segmented geometry a fraction of a voxel off moves every marker alike. With a finer
mesh of the same shape (:class:`MeshError`) the baseline is solved on it too, and the stage mesh's
error in the markers' displacement and the sectors' strains is estimated by Richardson's
extrapolation, e_h = (q_(h/r) - q_h) r^p / (r^p - 1) for a refinement ratio r and an order p
(:func:`richardson_error`); with the geometry moved as a segmentation error would move it
(:class:`GeometryError`), the baseline's change there is the geometry's. The problem whitens each
series against these shapes (:class:`~cardiocal.discrepancy.phantom.PhantomProblem`). If either
run does not converge (the rigid apex bond's rim singularity can stop a finer mesh's cycle), the
case keeps neither shape: the mesh's shape alone, without the geometry's, made the intervals worse
than the witnesses alone under a geometry error (docs/discrepancy.md), so the case falls back to
the witnesses and the JSON says why (:func:`model_error_summary`).

With ``workers`` > 1 the cases' models live in that many processes (one thread each), so that
the cases' runs go side by side; the numbers are the same as in one process.
"""

from __future__ import annotations

import dataclasses
import logging
import logging.handlers
import multiprocessing
import time
from collections.abc import Callable, Mapping
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field
from typing import cast

import numpy as np
from scipy.interpolate import CubicSpline
from skfem import MeshTet2
from threadpoolctl import threadpool_limits

from cardiocal.discrepancy.candidates import Candidate
from cardiocal.discrepancy.phantom import (
    FE_CANDIDATES,
    CaseTrajectories,
    MeasuredStrain,
    PhantomProblem,
    discovery_library,
    measured_for_case,
    physics,
)
from cardiocal.discrepancy.selection import Analysis, Settings, analyse
from cardiocal.errors import ConvergenceError, InputError
from cardiocal.fe import (
    Options,
    Solution,
    flexibility_sensitivity,
    point_sensitivities,
    sensitivities,
)
from cardiocal.fe.post import folded_elements
from cardiocal.imaging.bsdir import COMPONENTS as STRAIN_COMPONENTS
from cardiocal.imaging.bsdir import MIN_INSIDE_FRACTION, sector_strain_at_steps
from cardiocal.imaging.strain_store import SectorStrains
from cardiocal.motion import ApexMotionTable
from cardiocal.phantom.drive import apex_rim_elements
from cardiocal.phantom.markers import MeasuredComponent
from cardiocal.phantom.sampling import locate_inside
from cardiocal.phantom.simulate import PhantomRun, cycle_conditions, simulate_cycle

log = logging.getLogger("cardiocal")
#: the model-error sources of the registration's draws are "registration_<k>"
REGISTRATION = "registration"


@dataclass(frozen=True)
class RefineSettings:
    """When the FE model is solved again (module docstring); config
    ``discrepancy_phantom.fe_runs``."""

    #: an estimate within this many of its standard errors of a run needs no new run (measured: a
    #: step of d standard errors from a run with its exact slope moved the next estimate by 0.02 of
    #: them at d = 0.8 on the shipped data, by 0.17 at d = 13 on the tube)
    tolerance_se: float = 1.0
    #: most runs of a candidate beyond the baseline
    max_runs: int = 4

    @classmethod
    def from_config(cls, section: Mapping, source: str | None = None) -> RefineSettings:
        tolerance, runs = float(section["tolerance_se"]), int(section["max_runs"])
        if not (np.isfinite(tolerance) and tolerance > 0) or runs < 1:
            raise InputError(
                source,
                "discrepancy_phantom.fe_runs",
                f"tolerance_se > 0 and max_runs >= 1 expected, got {dict(section)}",
            )
        return cls(tolerance, runs)


def baseline_folds(run: PhantomRun) -> dict:
    """The smallest J at the element nodes over the baseline cycle
    (:func:`cardiocal.fe.post.folded_elements`), its time and element centroid (mm), whether that
    element touches the rim of the driven apex face
    (:func:`cardiocal.phantom.drive.apex_rim_elements`), the number of steps with J <= 0 there, and
    the marker nearest that element with its distance (mm): a fold near a marker makes its misfit
    the model's numerics as much as its physics."""
    assert run.solution is not None
    folds = folded_elements(run.solution)
    worst = int(np.argmin(folds.min_jacobian))
    centroid = folds.centroid_mm[worst]
    on_rim = bool(apex_rim_elements(run.solution.space.mesh)[folds.element[worst]])
    distance = np.linalg.norm(np.asarray(run.marker_reference_mm) - centroid, axis=1)
    return {
        "min_node_jacobian": float(folds.min_jacobian[worst]),
        "time_s": float(run.solution.times[worst]),
        "element_centroid_mm": centroid.tolist(),
        "on_apex_rim": on_rim,
        "folded_steps": int(folds.folded_steps.size),
        "steps": int(run.solution.times.size),
        "nearest_marker": int(run.marker_ids[int(np.argmin(distance))]),
        "nearest_marker_distance_mm": float(distance.min()),
    }


def _problem_of(
    candidate: str,
    shear_modulus_kpa: float,
    motion: ApexMotionTable,
    apex_stiffness_kpa_per_mm: float | None = None,
) -> Callable[[np.ndarray], tuple]:
    """theta -> (material, boundary conditions) of an FE candidate, for
    :func:`cardiocal.fe.sensitivities` (the apex bond rigid, or compliant of
    ``apex_stiffness_kpa_per_mm``: :func:`cardiocal.phantom.drive.apex_drive`)."""

    def problem_of(theta: np.ndarray) -> tuple:
        material, base = physics(candidate, float(theta[0]), shear_modulus_kpa)
        return material, cycle_conditions(base, motion, apex_stiffness_kpa_per_mm)

    return problem_of


def run_slopes(
    run: PhantomRun,
    candidate: str,
    value: float,
    shear_modulus_kpa: float,
    motion: ApexMotionTable,
    apex_stiffness_kpa_per_mm: float | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    """dU/dtheta (n_steps + 1, n_markers, 3) at the markers of a run of ``candidate`` at ``value``
    (module docstring), zero at the rest state, and the nodal du/dtheta (n_steps, n_nodes, 3) and
    dp/dtheta (n_steps, n_vertices; None for the flexibility at c = 0, which gives du only); the
    run's apex bond is rigid or compliant of ``apex_stiffness_kpa_per_mm``."""
    assert run.problem is not None and run.solution is not None
    if candidate == "base_compliance" and value == 0.0:
        nodal, pressure = (
            flexibility_sensitivity(run.problem, run.solution, "base") / shear_modulus_kpa,
            None,
        )
    else:
        found = sensitivities(
            _problem_of(candidate, shear_modulus_kpa, motion, apex_stiffness_kpa_per_mm),
            (candidate,),
            (value,),
            run.problem,
            run.solution,
        )
        nodal, pressure = found.displacement_mm[:, 0], found.pressure_kpa[:, 0]
    at_markers = point_sensitivities(run.solution, nodal, run.marker_reference_mm.T)[:, 0]
    return np.concatenate([np.zeros((1,) + at_markers.shape[1:]), at_markers]), nodal, pressure


def predicted(
    solution: Solution, nodal: np.ndarray, pressure: np.ndarray | None, change: float
) -> Solution:
    """A run's states moved to first order by ``change`` of its parameter: the warm start of a
    run at a nearby value (its Newton iterations start O(change^2) from the solution)."""
    return dataclasses.replace(
        solution,
        displacement_mm=solution.displacement_mm + change * nodal,
        pressure_kpa=solution.pressure_kpa
        if pressure is None
        else solution.pressure_kpa + change * pressure,
    )


@dataclass(frozen=True)
class MeshError:
    """A finer mesh of the stage mesh's shape, ``refinement`` times finer (element size ratio r),
    and the order p at which the markers and the sector strains converge (module docstring)."""

    mesh: MeshTet2
    refinement: float
    order: float = 1.0

    def __post_init__(self) -> None:
        if not (self.refinement > 1.0 and self.order > 0.0):
            raise ValueError(
                f"a refinement ratio > 1 and an order > 0, got {self.refinement}, {self.order}"
            )


@dataclass(frozen=True)
class GeometryError:
    """The stage mesh moved as a defensible segmentation error would move it (for example scaled
    about the long axis), with the markers' references moved alike: the baseline's change there is
    a shape of the geometry's error (module docstring)."""

    mesh: MeshTet2
    references: dict[int, np.ndarray]


def richardson_error(
    coarse: np.ndarray, fine: np.ndarray, refinement: float, order: float
) -> np.ndarray:
    """The coarse solution's discretisation error E* - E_h ~ (E_(h/r) - E_h) r^p / (r^p - 1)
    (Richardson's extrapolation, the error ~ C h^p; Roache 1998, Verification and Validation in
    Computational Science and Engineering, section 5.4)."""
    gain = refinement**order
    return (fine - coarse) * gain / (gain - 1.0)


@dataclass
class CaseModel:
    """The FE model of one case for the FE candidates: its runs and the trajectories they give."""

    mesh: MeshTet2
    motion: ApexMotionTable
    references: dict[int, np.ndarray]
    shear_modulus_kpa: float
    step_s: float
    options: Options
    candidates: tuple[str, ...] = FE_CANDIDATES
    #: the apex bond of every run: None rigid (the paper's), else the compliant bond's k
    #: (``phantom_fe``)
    apex_stiffness_kpa_per_mm: float | None = None
    trajectories: CaseTrajectories | None = None
    #: (candidate, value) -> the run's solution (warm starts); the baseline under (None, 0.0)
    solutions: dict = field(default_factory=dict)
    #: (candidate, value) -> the run's nodal (du/dtheta, dp/dtheta) (warm starts; :func:`predicted`)
    nodal_slopes: dict = field(default_factory=dict)
    #: candidate -> why its runs stopped short of its estimate (a run that did not converge)
    stopped: dict = field(default_factory=dict)
    solve_s: float = 0.0
    #: where the baseline cycle folds an element (:func:`baseline_folds`), set by
    #: :meth:`solve_baseline`
    folds: dict | None = None
    #: tagged-MRI sector -> (3, n) reference points (mm) whose FE sector strains the runs carry
    #: (:class:`~cardiocal.imaging.strain_store.SectorStrains`; empty: markers only)
    strain_points: dict[str, np.ndarray] = field(default_factory=dict)
    #: the file the sector points came from (named in the error when a sector misses the mesh)
    strain_source: str | None = None
    #: sector -> (points kept in the mesh, their location), found at the baseline run
    strain_locations: dict = field(default_factory=dict)
    #: a finer mesh whose baseline gives the baseline's discretisation error (None: not estimated)
    mesh_error: MeshError | None = None
    #: the stage's geometry moved as a segmentation error would (None: not estimated)
    geometry_error: GeometryError | None = None
    #: draws of the registration's error in the sector strains estimated on the model's motion
    #: (frame times (s), per draw sector -> (frames, 3) in :data:`STRAIN_COMPONENTS`;
    #: :mod:`cardiocal.imaging.registration_error`); None: not estimated
    registration_error: tuple[np.ndarray, list[dict[str, np.ndarray]]] | None = None
    #: why the baseline's model error was not estimated (a run of its that did not converge)
    model_error_stopped: str | None = None

    def _sector_strains(
        self, run: PhantomRun, nodal: np.ndarray | None = None
    ) -> tuple[np.ndarray, np.ndarray | None]:
        """:func:`run_sector_strains` of a run at the model's sectors (located at the first run)."""
        assert run.solution is not None
        if not self.strain_locations:
            self.strain_locations = locate_sectors(
                run.solution, self.strain_points, self.strain_source
            )
        return run_sector_strains(run.solution, self.strain_locations, nodal)

    def _cycle(
        self,
        mesh: MeshTet2,
        references: dict[int, np.ndarray],
        candidate: str | None,
        value: float,
        guess=None,
    ) -> PhantomRun:
        """The cycle of ``candidate`` at ``value`` on ``mesh``, its markers at ``references``,
        with the model's drive, material, steps, solver and apex bond (its seconds counted)."""
        start = time.perf_counter()
        material, base = physics(candidate, value, self.shear_modulus_kpa)
        try:
            return simulate_cycle(
                mesh,
                material,
                self.motion,
                base,
                references,
                self.step_s,
                self.options,
                apex_stiffness_kpa_per_mm=self.apex_stiffness_kpa_per_mm,
                guess=guess,
            )
        finally:
            self.solve_s += time.perf_counter() - start

    def _simulate(self, candidate: str | None, value: float, guess=None) -> PhantomRun:
        run = self._cycle(self.mesh, self.references, candidate, value, guess)
        self.solutions[(candidate, value)] = run.solution
        return run

    def solve_baseline(self) -> CaseTrajectories:
        """The baseline run and every candidate's slope at 0 (module docstring), with the sector
        strains and their slopes when the model has sectors."""
        run = self._simulate(None, 0.0)
        self.folds = baseline_folds(run)
        start = time.perf_counter()
        with_strains = bool(self.strain_points)
        baseline_strain = self._sector_strains(run)[0] if with_strains else None
        slopes, strain, strain_slope = {}, {}, {}
        for name in self.candidates:
            slopes[name], *self.nodal_slopes[(name, 0.0)] = run_slopes(
                run, name, 0.0, self.shear_modulus_kpa, self.motion, self.apex_stiffness_kpa_per_mm
            )
            if with_strains:
                assert baseline_strain is not None
                strain[name], strain_slope[name] = (
                    baseline_strain[None],
                    self._sector_strains(run, self.nodal_slopes[(name, 0.0)][0])[1][None],  # type: ignore[index]  # a slope when nodal is given
                )
        self.solve_s += time.perf_counter() - start
        self.trajectories = CaseTrajectories(
            run.time_s,
            run.marker_ids,
            {name: np.zeros(1) for name in self.candidates},
            {name: run.marker_displacement_mm[None] for name in self.candidates},
            np.asarray(run.marker_reference_mm),
            np.asarray(run.marker_displacement_gradient),
            {name: slopes[name][None] for name in self.candidates},
            run.marker_displacement_mm,
            tuple(self.strain_points) if with_strains else (),
            strain if with_strains else None,
            strain_slope if with_strains else None,
            baseline_strain,
            *self._model_errors(run, baseline_strain),
        )
        return self.trajectories

    def _baseline_on(
        self, mesh: MeshTet2, references: dict[int, np.ndarray], what: str
    ) -> tuple[np.ndarray, np.ndarray | None]:
        """The baseline's markers (n_steps, n_markers, 3; mm) and sector strains (None without
        sectors) on another mesh (``what``, named in a ConvergenceError), its markers at
        ``references``."""
        try:
            run = self._cycle(mesh, references, None, 0.0)
        except ConvergenceError as error:
            raise ConvergenceError(f"the baseline on {what}: {error}", error.element) from error
        if not self.strain_points:
            return run.marker_displacement_mm, None
        assert run.solution is not None
        located = locate_sectors(run.solution, self.strain_points, self.strain_source)
        return run.marker_displacement_mm, run_sector_strains(run.solution, located)[0]

    def _model_errors(
        self, run: PhantomRun, baseline_strain: np.ndarray | None
    ) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray]]:
        """Source -> a shape of the baseline's model error in the markers (mm) and in the sector
        strains: "mesh", :func:`richardson_error` against :attr:`mesh_error`'s finer mesh;
        "geometry", the change on :attr:`geometry_error`'s moved geometry; and in the strains
        alone, "registration", :attr:`registration_error` (kept when the runs of the other two
        stop)."""
        markers: dict[str, np.ndarray] = {}
        strains: dict[str, np.ndarray] = {}
        try:
            if self.mesh_error is not None:
                fine, fine_strain = self._baseline_on(
                    self.mesh_error.mesh, self.references, "the finer mesh"
                )
                ratio, order = self.mesh_error.refinement, self.mesh_error.order
                markers["mesh"] = richardson_error(run.marker_displacement_mm, fine, ratio, order)
                if baseline_strain is not None:
                    assert fine_strain is not None
                    strains["mesh"] = richardson_error(baseline_strain, fine_strain, ratio, order)
            if self.geometry_error is not None:
                moved, moved_strain = self._baseline_on(
                    self.geometry_error.mesh, self.geometry_error.references, "the moved geometry"
                )
                markers["geometry"] = moved - run.marker_displacement_mm
                if baseline_strain is not None:
                    assert moved_strain is not None
                    strains["geometry"] = moved_strain - baseline_strain
        except ConvergenceError as error:  # the fit keeps the witnesses alone (module docstring)
            self.model_error_stopped = str(error)
            log.warning("no model error of the mesh and geometry: %s", error)
            markers, strains = {}, {}
        if self.registration_error is not None and baseline_strain is not None:
            strains |= self._registration_error_at(run.time_s)
        return markers, strains

    def _registration_error_at(self, time_s: np.ndarray) -> dict[str, np.ndarray]:
        """The square-root columns k of each strain series' registration covariance, estimated
        from :attr:`registration_error`'s draws (:func:`cardiocal.imaging.registration_error.
        covariance_roots`), as sources "registration_<k>" at the solver's times (n_steps,
        n_sectors, 3): a cubic spline over the frames (exact where the steps are frames), held at
        the first and last frame beyond them."""
        from cardiocal.imaging.registration_error import covariance_roots

        assert self.registration_error is not None
        frame_s, draws = self.registration_error
        roots = np.stack(
            [
                np.stack(
                    [
                        covariance_roots(np.array([draw[name][:, c] for draw in draws]))
                        for c in range(len(STRAIN_COMPONENTS))
                    ],
                    axis=1,
                )
                for name in self.strain_points
            ],
            axis=1,
        )  # (frames, sectors, components, columns)
        at = np.clip(time_s, frame_s[0], frame_s[-1])
        on_steps = CubicSpline(frame_s, roots, axis=0)(at)
        return {f"{REGISTRATION}_{k}": on_steps[..., k] for k in range(roots.shape[-1])}

    def add_run(self, candidate: str, value: float) -> CaseTrajectories:
        """Solve ``candidate`` at ``value`` (warm-started from its nearest run, moved by its slope:
        :func:`predicted`) with its slope, and add it to the trajectories."""
        assert self.trajectories is not None
        runs = self.trajectories.values[candidate]
        nearest = float(runs[np.argmin(np.abs(runs - value))])
        guess = predicted(  # type: ignore[call-arg]  # star-args holds two items
            self.solutions[(None if nearest == 0.0 else candidate, nearest)],
            *self.nodal_slopes[(candidate, nearest)],
            value - nearest,
        )
        run = self._simulate(candidate, value, guess)
        start = time.perf_counter()
        slope, *self.nodal_slopes[(candidate, value)] = run_slopes(
            run,
            candidate,
            value,
            self.shear_modulus_kpa,
            self.motion,
            self.apex_stiffness_kpa_per_mm,
        )
        strain = (
            self._sector_strains(run, self.nodal_slopes[(candidate, value)][0])
            if self.strain_points
            else (None, None)
        )
        self.solve_s += time.perf_counter() - start
        self.trajectories = self.trajectories.with_run(
            candidate, value, run.marker_displacement_mm, slope, *strain
        )
        return self.trajectories


def mesh_error_of(section: Mapping, refined_mesh: MeshTet2 | None) -> MeshError | None:
    """``discrepancy_phantom.mesh_error`` (refine, refinement, order) on ``refined_mesh``: None
    when ``refine`` is off."""
    if not section["refine"]:
        return None
    if refined_mesh is None:
        raise ValueError("mesh_error.refine needs the refined mesh")
    return MeshError(refined_mesh, float(section["refinement"]), float(section["order"]))


def radially_scaled(mesh: MeshTet2, radial_scale: float, screened, settings) -> GeometryError:
    """The stage mesh scaled about the long axis (x = y = 0) by 1 + ``radial_scale``, the markers'
    references found on it as on the stage mesh (:func:`~cardiocal.discrepancy.phantom.
    measured_for_case`): a segmentation that put the boundary that fraction of the radius off."""
    moved = mesh.scaled((1.0 + radial_scale, 1.0 + radial_scale, 1.0))
    return GeometryError(moved, measured_for_case(moved, screened, settings)[0])


def case_model(
    mesh: MeshTet2,
    motion: ApexMotionTable,
    screened,
    settings,
    step_s: float,
    strains: SectorStrains | None = None,
    strains_path: str | None = None,
    mesh_error: MeshError | None = None,
    geometry_radial_scale: float = 0.0,
) -> tuple[CaseModel, list[MeasuredComponent]]:
    """The FE model of one case and its measured components, from its fitted apex ``motion`` and
    screened markers (:func:`~cardiocal.discrepancy.phantom.measured_for_case`; ``settings``: the
    :class:`~cardiocal.phantom.stage.PhantomSettings`: its material, solver and apex bond), with
    quasi-static steps of ``step_s``; with the case's tagged-MRI ``strains`` (read from
    ``strains_path``), its runs also carry the FE strains of their sectors; with ``mesh_error``, the
    baseline's discretisation error is estimated on its finer mesh, and with
    ``geometry_radial_scale`` > 0 its geometry's error (:func:`radially_scaled`); a strain file
    with the registration's estimated error gives the strains that shape too."""
    references, measured = measured_for_case(mesh, screened, settings)
    model = CaseModel(
        mesh,
        motion,
        references,
        settings.shear_modulus_kpa,
        step_s,
        settings.options,
        apex_stiffness_kpa_per_mm=settings.apex_attachment_stiffness_kpa_per_mm,
        mesh_error=mesh_error,
        geometry_error=radially_scaled(mesh, geometry_radial_scale, screened, settings)
        if geometry_radial_scale > 0
        else None,
    )
    if strains is not None:
        model.strain_points, model.strain_source = (
            dict(sorted(strains.reference_points_mm.items())),
            strains_path,
        )
        if strains.registration_error is not None:
            model.registration_error = (
                strains.time_s,
                [
                    {
                        name: np.stack([e[c] for c in STRAIN_COMPONENTS], axis=-1)
                        for name, e in draw.items()
                    }
                    for draw in strains.registration_error
                ],
            )
    return model, measured


def run_sector_strains(
    solution: Solution,
    located: Mapping[str, tuple[np.ndarray, tuple]],
    nodal: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray | None]:
    """A run's sector means of Err, Ezz, Erz (n_steps + 1, n_sectors, 3; zero at rest) at the
    sectors ``located`` by :func:`locate_sectors`, and with a nodal du/dtheta ``nodal`` their
    slopes (:func:`cardiocal.imaging.bsdir.sector_strain_at_steps`; None without it)."""
    pairs = [
        sector_strain_at_steps(solution, points, location, nodal)
        for points, location in located.values()
    ]
    rest = np.zeros((1, len(pairs), 3))
    strain = np.concatenate([rest, np.stack([pair[0] for pair in pairs], axis=1)])
    return strain, None if nodal is None else np.concatenate(
        [rest, np.stack([pair[1] for pair in pairs], axis=1)]  # type: ignore[misc]  # slopes set with nodal
    )


def locate_sectors(
    solution: Solution, points: Mapping[str, np.ndarray], source: str | None = None
) -> dict[str, tuple[np.ndarray, tuple]]:
    """sector -> (its reference points in the mesh, their location)
    (:func:`cardiocal.phantom.sampling.locate_inside`); a sector with less than
    :data:`cardiocal.imaging.bsdir.MIN_INSIDE_FRACTION` of its points in the mesh is refused, naming
    the file ``source`` and the sector."""
    located = {}
    for name, sector_points in points.items():
        kept, location = locate_inside(solution, sector_points)
        if kept.sum() < MIN_INSIDE_FRACTION * kept.size:
            raise InputError(
                source,
                f"sectors/{name}/reference_points_mm",
                f"only {kept.sum()} of its {kept.size} points lie in the FE mesh (at least "
                f"{MIN_INSIDE_FRACTION:.0%}): a sector of another slice or geometry?",
            )
        located[name] = (sector_points[:, kept], location)
    return located


def runs_wanted(
    analysis: Analysis,
    problem: PhantomProblem,
    refine: RefineSettings,
    stopped: Mapping[str, str] = {},
) -> dict[str, float]:
    """{FE candidate: value} of the fitted FE candidates whose whole-data estimate is not on a run
    (module docstring); not for a candidate held on a bound other than the baseline's (it cannot be
    named: :func:`cardiocal.discrepancy.selection.extension_on_bound`) or in ``stopped`` (a run of
    it failed)."""
    wanted = {}
    for entry in analysis.ranking:
        name = entry["name"]
        if (
            not entry.get("fitted")
            or name not in FE_CANDIDATES
            or name not in problem.candidates
            or name in stopped
            or entry.get("extension_on_bound")
        ):
            continue
        (parameter,) = entry["parameters"]
        value, se = float(parameter["value"]), float(parameter["standard_error"])
        runs = next(iter(problem.trajectories.values())).values[name]
        typical = problem.candidates[name].parameters[0].typical
        if np.min(np.abs(runs - value)) <= max(
            refine.tolerance_se * se if np.isfinite(se) else 0.0, 1e-6 * typical
        ):
            continue
        if runs.size - 1 >= refine.max_runs:
            log.warning(
                "%s: estimate %.4g off its %d FE runs %s; stopped at max_runs",
                name,
                value,
                runs.size,
                runs.tolist(),
            )
            continue
        wanted[name] = value
    return wanted


#: the models of the worker process (:class:`_Runner`)
_WORKER: dict = {}


def _start_worker(models: dict[str, CaseModel], queue) -> None:
    """Worker initialiser: its cases' models, one BLAS thread, its log records to the parent."""
    _WORKER["models"] = models
    _WORKER["threads"] = threadpool_limits(limits=1)
    logging.basicConfig(
        level=logging.INFO,
        format="%(message)s",
        handlers=[logging.handlers.QueueHandler(queue)],
        force=True,
    )


def _in_worker(
    case: str, method: str, args: tuple
) -> tuple[CaseTrajectories, float, dict | None, str | None]:
    model = _WORKER["models"][case]
    getattr(model, method)(*args)
    return model.trajectories, model.solve_s, model.folds, model.model_error_stopped


class _Runner:
    """Calls a :class:`CaseModel` method for every case, in this process or in ``workers`` processes
    holding the cases' models (the parent's copies keep the trajectories and the FE seconds)."""

    def __init__(self, models: dict[str, CaseModel], workers: int):
        self.models = models
        self.pools: dict[str, ProcessPoolExecutor] = {}
        if workers > 1 and len(models) > 1:
            context = multiprocessing.get_context(
                "fork"
            )  # spawn would rerun a workflow script's module
            self.queue = context.Queue()
            self.listener = logging.handlers.QueueListener(
                self.queue, *logging.getLogger().handlers, respect_handler_level=True
            )
            self.listener.start()
            cases = sorted(models)
            for k in range(min(workers, len(cases))):
                mine = cases[k::workers]
                pool = ProcessPoolExecutor(
                    1,
                    mp_context=context,
                    initializer=_start_worker,
                    initargs=({case: models[case] for case in mine}, self.queue),
                )
                self.pools.update({case: pool for case in mine})

    def call(self, method: str, *args) -> None:
        """``method(*args)`` of every case's model; the first ConvergenceError after
        all have run."""
        futures = {
            case: pool.submit(_in_worker, case, method, args) for case, pool in self.pools.items()
        }
        failures = []
        for case, model in self.models.items():
            try:
                if case in futures:
                    (
                        model.trajectories,
                        model.solve_s,
                        model.folds,
                        model.model_error_stopped,
                    ) = futures[case].result()
                else:
                    getattr(model, method)(*args)
            except ConvergenceError as error:
                failures.append(error)
        if failures:
            raise failures[0]

    def close(self) -> None:
        if self.pools:
            for pool in set(self.pools.values()):
                pool.shutdown()
            self.listener.stop()


def analyse_on_fe(
    models: dict[str, CaseModel],
    measured: dict[str, list[MeasuredComponent]],
    candidates: dict[str, Candidate],
    settings: Settings,
    refine: RefineSettings = RefineSettings(),
    workers: int = 1,
    measured_strain: dict[str, list[MeasuredStrain]] | None = None,
) -> tuple[Analysis, PhantomProblem]:
    """The method on the FE model (module docstring): the baseline runs, then runs at the fitted
    FE candidates' estimates until none is off a run; the tagged-MRI strains ``measured_strain``
    (case -> series) are fitted beside the markers when given (the models must carry their sectors:
    :func:`case_model`). Returns the last analysis and its problem."""
    fe_candidates = tuple(name for name in FE_CANDIDATES if name in candidates)
    for model in models.values():
        model.candidates = fe_candidates
    runner = _Runner(models, workers)
    stopped: dict[str, str] = {}
    try:
        log.info(
            "baseline FE runs of cases %s and slopes of %s",
            ", ".join(sorted(models)),
            ", ".join(fe_candidates) or "no FE candidate",
        )
        runner.call("solve_baseline")
        while True:
            problem = PhantomProblem(
                {
                    case: cast(CaseTrajectories, model.trajectories)
                    for case, model in models.items()
                },
                measured,
                candidates,
                measured_strain,
            )
            analysis = analyse(
                problem,
                settings,
                library=lambda series, problem=problem: discovery_library(problem, series),  # type: ignore[misc]  # default arg
            )
            wanted = runs_wanted(analysis, problem, refine, stopped)
            if not wanted:
                for model in models.values():
                    model.stopped = dict(stopped)
                return analysis, problem
            for name, value in wanted.items():
                log.info("FE runs of %s at %.5g (cases %s)", name, value, ", ".join(sorted(models)))
                try:
                    runner.call("add_run", name, value)
                except ConvergenceError as error:  # the candidate keeps the runs it has
                    log.warning(
                        "%s: no FE run at %.5g (%s); its estimate "
                        "stays on the interpolant of its runs",
                        name,
                        value,
                        error,
                    )
                    stopped[name] = f"no FE run at {value:.5g}: {error}"
    finally:
        runner.close()


def largest(error: np.ndarray, components) -> dict[str, float]:
    """Component -> the largest |error| over the steps of an (n_steps, 3) error."""
    return dict(zip(components, np.abs(error).max(axis=0).tolist(), strict=True))


def model_error_summary(models: Mapping[str, CaseModel]) -> dict | None:
    """The shapes of the baseline's model error, for the JSON: how each was made and, per source
    and case, each marker's and sector's largest |error| over the cycle in each component (mm for
    the markers' u, v, w; strain for Err, Ezz, Erz). None without any."""
    first = next(iter(models.values()))
    out: dict = {}
    stopped = {
        case: model.model_error_stopped
        for case, model in models.items()
        if model.model_error_stopped is not None
    }
    if first.mesh_error is not None:
        out["mesh"] = {
            "refinement": first.mesh_error.refinement,
            "order": first.mesh_error.order,
            "method": "Richardson's extrapolation from the baseline on a finer mesh",
        }
    if first.geometry_error is not None:
        out["geometry"] = {"method": "the baseline's change on the moved geometry"}
    if first.registration_error is not None:
        out[REGISTRATION] = {
            "draws": len(first.registration_error[1]),
            "method": "a Gaussian process over the frames, C_ij = a_i a_j rho^|i - j|, its "
            "hyperparameters from noise draws of the registration's sector strains of the "
            "baseline's motion imaged like the series, minus the baseline's own "
            "(cardiocal.imaging.registration_error; strains only)",
        }
    if not out:
        return None
    for source, entry in out.items():
        entry["largest_marker_error_mm"], entry["largest_strain_error"] = {}, {}
        for case, model in models.items():
            traj = model.trajectories
            assert traj is not None
            if case in stopped and source != "registration":
                continue
            if source in traj.model_error_mm:
                entry["largest_marker_error_mm"][case] = {
                    f"marker{marker}": largest(traj.model_error_mm[source][:, k], "uvw")
                    for k, marker in enumerate(traj.marker_ids)
                }
            shapes = [
                error
                for name, error in traj.strain_model_error.items()
                if name.split("_")[0] == source
            ]
            if shapes:  # the registration's: its SD a(t), the root of the covariance's diagonal
                entry["largest_strain_error"][case] = {
                    f"sector{sector}": largest(
                        np.sqrt(np.sum([e[:, k] ** 2 for e in shapes], axis=0)),
                        STRAIN_COMPONENTS,
                    )
                    for k, sector in enumerate(traj.sector_names)
                }
    return {
        "sources": out,
        "whitening": "each series against its noise and these shapes of unknown amplitudes "
        "(low-rank covariance; cardiocal.discrepancy.residuals.LowRankModelError)",
        "not_estimated": stopped,
    }


def model_error_sentence(summary: dict | None) -> str:
    """The front page's words on the cases whose mesh and geometry error could not be estimated
    (empty when every case has it, or none was asked for)."""
    if not summary or not summary["not_estimated"]:
        return ""
    cases = sorted(summary["not_estimated"])
    where = ": ".join(summary["not_estimated"][cases[0]].split(": ")[:2])  # the run and its step
    return (
        f" The stage's mesh and geometry error could not be estimated in case(s) "
        f"{', '.join(cases)} ({where} did not converge; model_error in the JSON gives why): their "
        "intervals rest on the witnesses alone."
    )


def fe_runs(models: Mapping[str, CaseModel]) -> dict:
    """The runs behind an analysis, for its JSON: each FE candidate's solved values, the cases'
    FE seconds (solves and slopes) and where their baseline cycles fold an element
    (:func:`baseline_folds`)."""
    first = next(iter(models.values())).trajectories
    assert first is not None
    return {
        "values": {name: first.values[name].tolist() for name in first.values},
        "solve_s": {case: model.solve_s for case, model in models.items()},
        "baseline_folds": {case: model.folds for case, model in models.items()},
        "stopped": next(iter(models.values())).stopped,
        "method": "Gauss-Newton on the FE model: runs with exact tangent-linear "
        "slopes at the accepted estimates, cubic Hermite between them",
    }
