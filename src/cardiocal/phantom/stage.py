"""The phantom-simulation stage: one case from its fitted apex motion and screened markers to a
:class:`cardiocal.phantom.fe_store.PhantomCase` (Zhu 2014, sections 4.2.3-5.3): markers 1-5, cavity
volumes (eq. 13), wall-volume conservation, strain and stress fields at the report times,
transmural paths (Figs 12-14). No file I/O: the rule's script writes the store and the ParaView
series.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass
from typing import Any

import numpy as np
from skfem import MeshTet2

from cardiocal.errors import InputError
from cardiocal.fe import (
    NeoHookean,
    Options,
    Solution,
    cylindrical_components,
    element_fields,
    evaluate,
)
from cardiocal.fe.kinematics import EYE
from cardiocal.fe.post import cavity_volumes, find_elements, folded_elements
from cardiocal.motion import ApexMotionTable, apex_plane_displacement
from cardiocal.phantom.drive import BaseSupport, apex_slip_mm
from cardiocal.phantom.fe_store import (
    CYLINDRICAL_INDEX,
    PhantomCase,
    ReportState,
    StoredStates,
    TransmuralPath,
)
from cardiocal.phantom.markers import ScreenedMarkers, marker_reference, ray_surface_hit
from cardiocal.phantom.simulate import PhantomRun, simulate_cycle

log = logging.getLogger("cardiocal")


@dataclass(frozen=True)
class PhantomSettings:
    """The ``phantom_fe`` config section (units in the names)."""

    shear_modulus_kpa: float
    time_step_s: float
    base_stiffness_kpa_per_mm: float | None
    #: None: the apex plane rigidly bonded to the disk (the paper's); a number: a compliant bond
    apex_attachment_stiffness_kpa_per_mm: float | None
    apex_marker: int
    marker_ids: tuple[int, ...]
    marker_camera: str
    marker_depth_axis: str
    marker_depth_mm: float
    marker_surface: str
    cavities: dict[str, str]
    paths: dict[str, dict[str, Any]]
    path_points: int
    options: Options

    @classmethod
    def from_params(cls, params: dict[str, Any], apex_marker: int) -> PhantomSettings:
        markers = params["markers"]
        return cls(
            shear_modulus_kpa=float(params["shear_modulus_kpa"]),
            time_step_s=float(params["time_step_s"]),
            base_stiffness_kpa_per_mm=params.get("base_stiffness_kpa_per_mm"),
            apex_attachment_stiffness_kpa_per_mm=params.get("apex_attachment_stiffness_kpa_per_mm"),
            apex_marker=int(apex_marker),
            marker_ids=tuple(int(i) for i in markers["ids"]),
            marker_camera=markers["camera"],
            marker_depth_axis=markers["depth_axis"],
            marker_depth_mm=float(markers["depth_mm"]),
            marker_surface=markers["surface"],
            cavities=dict(params["cavities"]),
            paths={str(k): dict(v) for k, v in params["paths"].items()},
            path_points=int(params["path_points"]),
            options=Options.from_config(params["solver"]),
        )


def wall_volume_mm3(solution: Solution, step: int | None) -> float:
    """Deformed volume of the wall, int J dV with the solver's quadrature
    (incompressibility check)."""
    space = solution.space
    if step is None:
        return float(space.ubasis.dx.sum())
    u = solution.displacement_mm[step]
    grad_u = np.zeros(space.ubasis.dx.shape + (3, 3))
    for a in range(space.ubasis.Nbfun):
        grad = np.moveaxis(space.ubasis.basis[a][0].grad, 0, -1)  # (n_el, n_q, 3)
        grad_u += u[space.ubasis.element_dofs[a]][:, None, :, None] * grad[:, :, None, :]
    return float(np.sum(np.linalg.det(EYE + grad_u) * space.ubasis.dx))


def cavity_volumes_mm3(solution: Solution, cavities: dict[str, str]) -> dict[str, np.ndarray]:
    """Each cavity's volume (mm^3) in the reference configuration and at every step (cavity name ->
    its endocardial boundary, as ``PhantomSettings.cavities``)."""
    steps = [None] + list(range(solution.times.size))
    return {name: cavity_volumes(solution, boundary, steps) for name, boundary in cavities.items()}


def marker_references(
    mesh: MeshTet2, screened: ScreenedMarkers, settings: PhantomSettings
) -> dict[int, np.ndarray]:
    """Reference positions of the surface markers ``settings.marker_ids`` (ray cast onto the mesh
    under their screened rest positions, :func:`cardiocal.phantom.markers.marker_reference`)."""
    missing = sorted(set(settings.marker_ids) - set(screened.marker_ids))
    if missing:
        raise InputError(
            None,
            "phantom_fe.markers.ids",
            f"markers {missing} were not screened (the markers "
            f"stage has {list(screened.marker_ids)})",
        )
    view = screened.view
    if (view.camera, view.depth_axis) != (settings.marker_camera, settings.marker_depth_axis):
        raise InputError(
            None,
            "phantom_fe.markers",
            f"camera {settings.marker_camera} looking along {settings.marker_depth_axis}, "
            f"but the markers were screened in {view.camera} along {view.depth_axis}",
        )
    return {
        marker: marker_reference(
            mesh,
            settings.marker_surface,
            screened.rest_position(marker),
            view,
            settings.marker_depth_mm,
        )
        for marker in settings.marker_ids
    }


def with_apex_marker(run: PhantomRun, motion: ApexMotionTable, apex_marker: int) -> PhantomRun:
    """The run with the apex marker added: it sits on the rim of the apex disk, O + (0, r, 0), and
    moves exactly with the disk (eq. 1), so it is computed from the motion, not sampled (with a
    compliant apex bond too: the marker is on the disk, not on the gel)."""
    reference = np.asarray(motion.centre_mm) + np.array([0.0, motion.radius_mm, 0.0])
    w_mm, theta_rad = motion.at(run.time_s)
    apex = np.stack(
        [
            apex_plane_displacement(reference[None], motion.centre_mm, w, theta)[0]
            for w, theta in zip(w_mm, theta_rad, strict=True)
        ]
    )
    return PhantomRun(
        run.time_s,
        run.marker_ids + (apex_marker,),
        np.vstack([run.marker_reference_mm, reference]),
        np.concatenate([run.marker_displacement_mm, apex[:, None, :]], axis=1),
        run.solution,
        problem=run.problem,
    )


def transmural_points(
    solution: Solution, path: dict[str, Any], endo: str, epi: str, n: int, inset_mm: float = 0.3
) -> np.ndarray:
    """n points (3, n) across the wall on the ray from the long axis at height ``z_mm`` along
    ``direction``, from the endocardium to the epicardium, each end ``inset_mm`` inside the wall.

    The ray meets the straight-sided facets; on a concave surface (the endocardium) they lie
    outside the curved P2 wall, so the inset grows until both ends lie in the mesh.
    """
    mesh = solution.space.mesh
    direction = np.asarray(path["direction"], dtype=float)
    direction = direction / np.linalg.norm(direction)
    start = np.array([0.0, 0.0, float(path["z_mm"])])
    inner = ray_surface_hit(mesh, endo, start, direction)
    outer = ray_surface_hit(mesh, epi, inner + 0.1 * direction, direction)
    for inset in inset_mm * np.arange(1, 11):
        ends = np.stack([inner + inset * direction, outer - inset * direction], axis=1)
        cells, _ = find_elements(solution, ends)
        if np.all(cells >= 0):
            break
    s = np.linspace(0.0, 1.0, n)
    return ends[:, :1] + s * (ends[:, 1:] - ends[:, :1])


def folds_in_words(min_jacobian: np.ndarray, centroid_mm: np.ndarray, times_s: np.ndarray) -> str:
    """One sentence on the folded elements of a cycle: each step's smallest node J and its
    element's reference centroid (:class:`cardiocal.fe.post.FoldedElements`, or the fe HDF5's
    ``quality`` group) at ``times_s``."""
    steps = np.flatnonzero(min_jacobian <= 0.0)
    if not steps.size:
        return f"no element folds (smallest J at an element node {min_jacobian.min():.2f})"
    worst = int(np.argmin(min_jacobian))
    where = ", ".join(f"{c:.1f}" for c in centroid_mm[worst])
    return (
        f"an element folds at a node in {steps.size} of {times_s.size} steps (t = "
        f"{times_s[steps[0]]:.2f} to {times_s[steps[-1]]:.2f} s; J = {min_jacobian[worst]:.2f} "
        f"at t = {times_s[worst]:.2f} s in the element at ({where}) mm): the solver's "
        "quadrature points do not see it, and the fields around it are not a deformation"
    )


def report_steps(run: PhantomRun, motion: ApexMotionTable) -> dict[str, int]:
    """Solution steps at the largest extension (min w) and the largest compression (max w)."""
    assert run.solution is not None
    w_mm, _ = motion.at(run.solution.times)
    return {"extension": int(np.argmin(w_mm)), "compression": int(np.argmax(w_mm))}


def transmural_path(
    solution: Solution,
    path: dict[str, Any],
    settings: PhantomSettings,
    report: dict[str, int],
) -> TransmuralPath:
    """The cylindrical Green strains (about the long axis) along one transmural path at the
    report steps (Zhu 2014, Figs 13-14)."""
    points = transmural_points(
        solution, path, settings.cavities["lv"], settings.marker_surface, settings.path_points
    )
    strain = {}
    for label, step in report.items():
        green = evaluate(solution, points, step=step).green_lagrange
        cylindrical = cylindrical_components(green, points, (0.0, 0.0, 0.0), (0.0, 0.0, 1.0))
        strain[label] = {c: cylindrical[:, i, j] for c, (i, j) in CYLINDRICAL_INDEX.items()}
    return TransmuralPath(
        points.T,
        np.linspace(0.0, 1.0, points.shape[1]),
        {label: float(solution.times[step]) for label, step in report.items()},
        strain,
    )


def report_state(solution: Solution, step: int) -> ReportState:
    """The element fields and the nodal displacement at one solved step."""
    fields = element_fields(solution, step)
    return ReportState(
        float(solution.times[step]),
        fields["green_lagrange"],
        fields["cauchy_kpa"],
        solution.displacement_mm[step],
    )


def stored_states(run: PhantomRun) -> StoredStates:
    """Every converged state with the reference state first (u = 0 and the pressure balancing the
    law's stress at F = I, :meth:`cardiocal.fe.Problem.reference_state`)."""
    solution, problem = run.solution, run.problem
    assert solution is not None and problem is not None
    reference_pressure_kpa = problem.reference_state()[problem.space.n_u :]
    return StoredStates(
        run.time_s,
        np.concatenate([np.zeros_like(solution.displacement_mm[:1]), solution.displacement_mm]),
        np.concatenate([reference_pressure_kpa[None], solution.pressure_kpa]),
        solution.relative_residuals,
    )


def simulate_phantom_case(
    mesh: MeshTet2,
    motion: ApexMotionTable,
    screened: ScreenedMarkers,
    settings: PhantomSettings,
    source: str | None = None,
) -> PhantomCase:
    """Simulate one case (its fitted apex motion, its screened markers) and compute every result
    of the stage (:class:`cardiocal.phantom.fe_store.PhantomCase`; ``run.solution`` holds the live
    solution, for the ParaView series). ``source`` names the motion in error messages."""
    references = marker_references(mesh, screened, settings)
    run = simulate_cycle(
        mesh,
        NeoHookean(settings.shear_modulus_kpa),
        motion,
        BaseSupport(settings.base_stiffness_kpa_per_mm),
        references,
        settings.time_step_s,
        settings.options,
        source=source,
        apex_stiffness_kpa_per_mm=settings.apex_attachment_stiffness_kpa_per_mm,
    )
    run = with_apex_marker(run, motion, settings.apex_marker)
    solution = run.solution
    assert solution is not None
    steps: list[int | None] = [None] + list(range(solution.times.size))
    report = report_steps(run, motion)
    folds = folded_elements(solution)
    if folds.folded_steps.size:
        log.warning("%s", folds_in_words(folds.min_jacobian, folds.centroid_mm, solution.times))
    k_base, k_apex = (
        settings.base_stiffness_kpa_per_mm,
        settings.apex_attachment_stiffness_kpa_per_mm,
    )
    return PhantomCase(
        shear_modulus_kpa=settings.shear_modulus_kpa,
        base="fixed" if k_base is None else f"spring {k_base} kPa/mm",
        apex_attachment=(
            "rigid (eq. 1 on every node)"
            if k_apex is None
            else f"compliant bond {k_apex} kPa/mm to the eq. 1 motion"
        ),
        run=run,
        cavity_volume_mm3=cavity_volumes_mm3(solution, settings.cavities),
        wall_volume_mm3=np.array([wall_volume_mm3(solution, step) for step in steps]),
        apex_slip_mm=np.concatenate([[0.0], apex_slip_mm(solution, motion)]),
        min_node_jacobian=np.concatenate([[1.0], folds.min_jacobian]),
        min_node_jacobian_centroid_mm=np.concatenate([np.full((1, 3), np.nan), folds.centroid_mm]),
        fields={label: report_state(solution, step) for label, step in report.items()},
        paths={
            name: transmural_path(solution, path, settings, report)
            for name, path in settings.paths.items()
        },
        states=stored_states(run),
        newton_iterations=len(solution.iterations),
        cutbacks=solution.cutbacks,
        factorisations=solution.factorisations,
    )


def case_summary(case: PhantomCase) -> dict[str, Any]:
    """The numbers the rule logs: solver effort, incompressibility, apex slip, folds, volumes."""
    wall = case.wall_volume_mm3
    residuals = case.states.relative_residuals if case.states is not None else np.zeros(1)
    return {
        "newton_iterations": case.newton_iterations,
        "factorisations": case.factorisations,
        "largest_relative_residual": float(residuals.max()),
        "wall_volume_change_max": float(np.max(np.abs(wall / wall[0] - 1.0))),
        "apex_slip_max_mm": float(case.apex_slip_mm.max()),
        "min_node_jacobian": float(case.min_node_jacobian[1:].min()),
        "folded_steps": int(np.sum(case.min_node_jacobian[1:] <= 0.0)),
        **{
            f"{name}_change_percent_range": [value["min"], value["max"]]
            for name, value in case.volume_change_range().items()
        },
    }
