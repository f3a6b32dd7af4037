"""The phantom-simulation stage: one case from raw files to ``results/fe/case_<X>.h5`` (Zhu 2014,
sections 4.2.3-5.3): markers 1-5, cavity volumes (eq. 13), wall-volume conservation, strain and
stress fields at the report times, transmural paths (Figs 12-14), an XDMF series for ParaView.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass
from pathlib import Path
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
    write_xdmf,
)
from cardiocal.fe.kinematics import EYE
from cardiocal.fe.post import cavity_volumes, folded_elements, locate
from cardiocal.io import Meta, atomic_hdf5, put_dataset
from cardiocal.motion import ApexMotionTable, apex_plane_displacement, read_apex_motion
from cardiocal.phantom.drive import BaseSupport, apex_slip_mm
from cardiocal.phantom.markers import ScreenedMarkers, marker_reference, ray_surface_hit
from cardiocal.phantom.simulate import PhantomRun, simulate_cycle

log = logging.getLogger("cardiocal")

_CYL_INDEX = {"rr": (0, 0), "tt": (1, 1), "zz": (2, 2), "rt": (0, 1), "rz": (0, 2), "tz": (1, 2)}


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
    """Deformed volume of the wall, int J dV with the solver's quadrature (incompressibility check)."""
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
            f"markers {missing} were not screened (the markers stage has {list(screened.marker_ids)})",
        )
    view = screened.view
    if (view.camera, view.depth_axis) != (settings.marker_camera, settings.marker_depth_axis):
        raise InputError(
            None,
            "phantom_fe.markers",
            f"camera {settings.marker_camera} looking along {settings.marker_depth_axis}, but the markers were screened in {view.camera} along {view.depth_axis}",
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
            for w, theta in zip(w_mm, theta_rad)
        ]
    )
    return PhantomRun(
        run.time_s,
        run.marker_ids + (apex_marker,),
        np.vstack([run.marker_reference_mm, reference]),
        np.concatenate([run.marker_displacement_mm, apex[:, None, :]], axis=1),
        run.solution,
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
        try:
            locate(solution, ends)
            break
        except InputError:
            continue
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
        f"an element folds at a node in {steps.size} of {times_s.size} steps (t = {times_s[steps[0]]:.2f} to {times_s[steps[-1]]:.2f} s; "
        f"J = {min_jacobian[worst]:.2f} at t = {times_s[worst]:.2f} s in the element at ({where}) mm): "
        "the solver's quadrature points do not see it, and the fields around it are not a deformation"
    )


def report_steps(run: PhantomRun, motion: ApexMotionTable) -> dict[str, int]:
    """Solution steps at the largest extension (min w) and the largest compression (max w)."""
    assert run.solution is not None
    w_mm, _ = motion.at(run.solution.times)
    return {"extension": int(np.argmin(w_mm)), "compression": int(np.argmax(w_mm))}


def run_phantom_case(
    mesh: MeshTet2,
    motion_h5,
    screened: ScreenedMarkers,
    settings: PhantomSettings,
    output_h5,
    xdmf_path,
    meta: Meta,
) -> dict[str, Any]:
    """Simulate one case (its fitted apex motion, its screened markers) and write every result of
    the stage; returns a small summary.

    ``xdmf_path`` gets a companion ``.h5`` of the same stem: it must differ from ``output_h5``.
    """
    if Path(xdmf_path).with_suffix(".h5").resolve() == Path(output_h5).resolve():
        raise InputError(xdmf_path, None, f"the XDMF's heavy-data file would overwrite {output_h5}")
    motion = read_apex_motion(motion_h5)
    references = marker_references(mesh, screened, settings)
    run = simulate_cycle(
        mesh,
        NeoHookean(settings.shear_modulus_kpa),
        motion,
        BaseSupport(settings.base_stiffness_kpa_per_mm),
        references,
        settings.time_step_s,
        settings.options,
        source=str(motion_h5),
        apex_stiffness_kpa_per_mm=settings.apex_attachment_stiffness_kpa_per_mm,
    )
    run = with_apex_marker(run, motion, settings.apex_marker)
    solution = run.solution
    assert solution is not None
    steps: list[int | None] = [None] + list(range(solution.times.size))
    volumes = cavity_volumes_mm3(solution, settings.cavities)
    wall = np.array([wall_volume_mm3(solution, step) for step in steps])
    at_report = report_steps(run, motion)
    slip = apex_slip_mm(solution, motion)
    folds = folded_elements(solution)
    if folds.folded_steps.size:
        log.warning(
            "%s: %s",
            Path(output_h5).name,
            folds_in_words(folds.min_jacobian, folds.centroid_mm, solution.times),
        )
    with atomic_hdf5(output_h5, meta) as handle:
        handle.attrs["shear_modulus_kpa"] = settings.shear_modulus_kpa
        handle.attrs["base"] = (
            "fixed"
            if settings.base_stiffness_kpa_per_mm is None
            else f"spring {settings.base_stiffness_kpa_per_mm} kPa/mm"
        )
        k_apex = settings.apex_attachment_stiffness_kpa_per_mm
        handle.attrs["apex_attachment"] = (
            "rigid (eq. 1 on every node)"
            if k_apex is None
            else f"compliant bond {k_apex} kPa/mm to the eq. 1 motion"
        )
        put_dataset(handle, "time_s", run.time_s, "s")
        markers = handle.create_group("markers")
        put_dataset(markers, "ids", np.array(run.marker_ids), "1")
        put_dataset(markers, "reference_mm", run.marker_reference_mm, "mm")
        put_dataset(
            markers,
            "displacement_mm",
            run.marker_displacement_mm,
            "mm",
            "(time, marker, [u, v, w])",
        )
        cavities = handle.create_group("cavities")
        for name, volume in volumes.items():
            put_dataset(cavities, f"{name}_volume_mm3", volume, "mm^3")
            put_dataset(
                cavities,
                f"{name}_change_percent",
                100.0 * (volume - volume[0]) / volume[0],
                "%",
                "Zhu 2014 eq. 13",
            )
        put_dataset(
            handle, "wall_volume_mm3", wall, "mm^3", "int J dV: constant for an incompressible wall"
        )
        put_dataset(
            handle,
            "apex_slip_mm",
            np.concatenate([[0.0], slip]),
            "mm",
            "largest |u - g| of the apex-face nodes from the disk's eq. 1 motion",
        )
        quality = handle.create_group("quality")
        quality.attrs["description"] = (
            "J = det F at every element's 10 nodes and centroid (cardiocal.fe.post.node_jacobians): J <= 0 is an element folded between the solver's quadrature points"
        )
        put_dataset(
            quality,
            "min_node_jacobian",
            np.concatenate([[1.0], folds.min_jacobian]),
            "1",
            "smallest J of the step (reference state first)",
        )
        put_dataset(
            quality,
            "min_node_jacobian_centroid_mm",
            np.concatenate([np.full((1, 3), np.nan), folds.centroid_mm]),
            "mm",
            "reference centroid of the element of the smallest J",
        )
        fields = handle.create_group("fields")
        paths = handle.create_group("paths")
        for label, step in at_report.items():
            group = fields.create_group(label)
            group.attrs["time_s"] = float(solution.times[step])
            for name, value in element_fields(solution, step).items():
                put_dataset(group, name, value, "kPa" if name == "cauchy_kpa" else "1")
            put_dataset(
                group,
                "displacement_mm",
                solution.displacement_mm[step],
                "mm",
                "at the P2 nodes (mesh.doflocs order)",
            )
        for path_name, path in settings.paths.items():
            points = transmural_points(
                solution,
                path,
                settings.cavities["lv"],
                settings.marker_surface,
                settings.path_points,
            )
            group = paths.create_group(path_name)
            put_dataset(group, "points_mm", points.T, "mm")
            thickness = np.linalg.norm(points[:, -1] - points[:, 0])
            put_dataset(
                group,
                "transmural_fraction",
                np.linspace(0, 1, points.shape[1]),
                "1",
                f"endo 0 to epi 1 over {thickness:.2f} mm",
            )
            for label, step in at_report.items():
                strain = evaluate(solution, points, step=step).green_lagrange
                cylindrical = cylindrical_components(
                    strain, points, (0.0, 0.0, 0.0), (0.0, 0.0, 1.0)
                )
                sub = group.create_group(label)
                sub.attrs["time_s"] = float(solution.times[step])
                for component, (i, j) in _CYL_INDEX.items():
                    put_dataset(sub, f"E_{component}", cylindrical[:, i, j], "1")
        stored = handle.create_group("solution")
        stored.attrs["description"] = (
            "converged states at every step (reference state first), for post-processing"
        )
        put_dataset(stored, "time_s", run.time_s, "s")
        zero_u = np.zeros((1,) + solution.displacement_mm.shape[1:])
        zero_p = np.full(
            (1, solution.pressure_kpa.shape[1]), settings.shear_modulus_kpa
        )  # p balancing P_W(I) = mu I
        stored.create_dataset(
            "displacement_mm",
            data=np.concatenate([zero_u, solution.displacement_mm]),
            compression="gzip",
        ).attrs["units"] = "mm"
        stored.create_dataset(
            "pressure_kpa", data=np.concatenate([zero_p, solution.pressure_kpa]), compression="gzip"
        ).attrs["units"] = "kPa"
        handle.attrs["newton_iterations"] = len(solution.iterations)
        handle.attrs["cutbacks"] = solution.cutbacks
        handle.attrs["factorisations"] = solution.factorisations
        put_dataset(
            stored,
            "relative_residuals",
            solution.relative_residuals,
            "1",
            "converged |R_u| / internal-force norm and |R_p| / wall volume at each step (tolerance: phantom_fe.solver.relative_tolerance)",
        )
    write_xdmf(xdmf_path, solution)
    return {
        "newton_iterations": len(solution.iterations),
        "factorisations": solution.factorisations,
        "largest_relative_residual": float(solution.relative_residuals.max()),
        "wall_volume_change_max": float(np.max(np.abs(wall / wall[0] - 1.0))),
        "apex_slip_max_mm": float(slip.max()),
        "min_node_jacobian": float(folds.min_jacobian.min()),
        "folded_steps": int(folds.folded_steps.size),
        **{
            f"{name}_change_percent_range": [
                float(np.min(100 * (v / v[0] - 1))),
                float(np.max(100 * (v / v[0] - 1))),
            ]
            for name, v in volumes.items()
        },
    }
