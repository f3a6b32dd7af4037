"""The truth run of the phantom: where markers 1-4 really went (Zhu 2014, section 5.1, Fig 5).

The measured motion of the surface markers is produced by the FE solver itself, run with physics
the workflow's default model lacks: the base plane is not fixed but rests on an elastic support
(stiffness ``base_stiffness_kpa_per_mm``, the cause the paper suspects for its under-estimated w),
on a finer mesh than the workflow's default, driven by the *truth* apex motion. Its outputs, the
marker positions at every camera frame, are small and committed in ``data/truth/truth_run/``;
``cardiocal synth --stage truth_run`` recomputes them (slow), ``--stage markers`` renders them
into the camera tracks (fast).

Marker references: each marker is embedded ``depth_mm`` under the outer surface, below the point
the marker camera sees at its truth (y, z) rest position (ray cast along the camera's depth axis).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from scipy.interpolate import CubicSpline
from skfem import MeshTet2

from cardiocal.fe import NeoHookean, Options
from cardiocal.motion import ApexMotionTable
from cardiocal.phantom.drive import BaseSupport
from cardiocal.phantom.markers import MarkerView, marker_reference
from cardiocal.phantom.simulate import simulate_cycle
from cardiocal.synth.markers import TruthApexMotion, frame_times, rig_from_truth
from cardiocal.synth.truth_run_files import TRUTH_RUN_DIR, read_positions_csv, write_positions_csv

__all__ = ["TRUTH_RUN_DIR", "read_positions_csv", "write_positions_csv"]


def truth_motion_table(
    truth: dict[str, Any], case: str, grid_step_s: float = 1e-3
) -> ApexMotionTable:
    """The truth apex motion of a case on a fine grid, in the form the FE drive reads."""
    motion = TruthApexMotion.from_truth(truth["apex_motion"], case)
    period = float(truth["apex_motion"]["period_s"])
    time_s = np.linspace(0.0, period, int(round(period / grid_step_s)) + 1)
    plane = truth["apex_plane"]
    return ApexMotionTable(
        time_s,
        motion.w_mm(time_s),
        motion.theta_rad(time_s),
        motion.w_spline.derivative()(time_s),
        motion.theta_spline.derivative()(time_s),
        tuple(plane["centre_mm"]),
        float(plane["radius_mm"]),
    )


def truth_marker_references(mesh: MeshTet2, truth: dict[str, Any]) -> dict[int, np.ndarray]:
    """Reference positions (mm) of markers 1-4 from their truth (seen) coordinates (the apex marker
    follows the drive exactly, eq. 1, and sits on the rim, outside the curved P2 mesh)."""
    spec = truth["truth_run"]["markers"]
    rig = rig_from_truth(truth["cameras"])
    camera = rig[spec["camera"]]
    view = MarkerView(camera.name, (camera.axis_of(0), camera.axis_of(1)), spec["depth_axis"])
    return {
        int(marker): marker_reference(
            mesh,
            spec["surface"],
            {k: float(v) for k, v in seen.items()},
            view,
            float(spec["depth_mm"]),
        )
        for marker, seen in spec["seen_mm"].items()
    }


def simulate_truth(
    mesh: MeshTet2,
    truth: dict[str, Any],
    case: str,
    material=None,
    base: BaseSupport | None = None,
    options: Options = Options(),
):
    """One cycle of the truth model (a :class:`PhantomRun` with its solution); ``material`` and
    ``base`` default to the truth run's (neo-Hookean, elastic base). The apex face is glued to the
    disk by the compliant bond of ``truth_run.apex_stiffness_kpa_per_mm`` (absent or
    null: rigid)."""
    settings = truth["truth_run"]
    apex_stiffness = settings.get("apex_stiffness_kpa_per_mm")
    return simulate_cycle(
        mesh,
        material or NeoHookean(float(settings["shear_modulus_kpa"])),
        truth_motion_table(truth, case),
        base or BaseSupport(settings["base_stiffness_kpa_per_mm"]),
        truth_marker_references(mesh, truth),
        float(settings["time_step_s"]),
        options,
        apex_stiffness_kpa_per_mm=None if apex_stiffness is None else float(apex_stiffness),
    )


def marker_positions_at_frames(
    run, truth: dict[str, Any]
) -> tuple[np.ndarray, dict[int, np.ndarray]]:
    """Marker positions (mm) of a truth run at the camera frames: (frame times, {marker: (n, 3)}),
    the run's steps interpolated by a cubic spline."""
    frames = frame_times(truth["cameras"], float(truth["apex_motion"]["period_s"]))
    at_frames = CubicSpline(run.time_s, run.marker_displacement_mm, axis=0)(frames)
    return frames, {
        marker: run.marker_reference_mm[i] + at_frames[:, i]
        for i, marker in enumerate(run.marker_ids)
    }


def run_truth_case(
    mesh: MeshTet2, truth: dict[str, Any], case: str, options: Options = Options()
) -> tuple[np.ndarray, dict[int, np.ndarray]]:
    """Marker positions (mm) at the camera frames of one case: (frame times, {marker: (n, 3)})."""
    return marker_positions_at_frames(simulate_truth(mesh, truth, case, options=options), truth)


def slice_points(truth: dict[str, Any], inside_mm: float = 0.8) -> np.ndarray:
    """Reference points (n, 3) of the tagged long-axis slice (truth ``tagged_slice``: the plane
    through the long axis spanned by two axes, a pixel grid) lying in the wall at least
    ``inside_mm`` from its surfaces (so that every one lies in the truth mesh)."""
    from cardiocal.synth.phantom import PhantomGeometry

    spec = truth["tagged_slice"]
    geometry = PhantomGeometry.from_truth(truth)
    c1 = np.arange(*spec["c1_range_mm"], spec["pixel_mm"])  # type: ignore[call-overload]  # star-unpacked config range
    c2 = np.arange(*spec["c2_range_mm"], spec["pixel_mm"])  # type: ignore[call-overload]  # star-unpacked config range
    grid_c1, grid_c2 = np.meshgrid(c1, c2)
    origin = np.asarray(spec["origin_mm"], dtype=float)
    axes = np.asarray(spec["axes"], dtype=float)
    points = origin + grid_c1.reshape(-1, 1) * axes[0] + grid_c2.reshape(-1, 1) * axes[1]
    solid = geometry.regions(points)["solid"]
    clearance = np.min(
        [geometry.distance_to(name, points) for name in geometry.ellipsoids()], axis=0
    )
    clearance = np.minimum(
        clearance, np.minimum(geometry.base_z_mm - points[:, 2], points[:, 2] - geometry.apex_z_mm)
    )
    return points[solid & (clearance > inside_mm)]


def sample_slice(solution, points_mm: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Displacement (n_steps, n, 3) of the FE solution at the points the mesh contains,
    and their mask."""
    from cardiocal.fe import evaluate
    from cardiocal.phantom.sampling import locate_inside

    keep, location = locate_inside(solution, points_mm.T)
    kept = points_mm[keep].T
    return np.stack(
        [
            evaluate(solution, kept, step=k, location=location).displacement_mm
            for k in range(solution.times.size)
        ]
    ), keep


def truth_mesh(
    truth: dict[str, Any], element_size_mm: float, voxel_mm: float = 1.0, path: Path | None = None
):
    """A 10-node mesh of the exact truth shape (not of a segmentation): the solid's volume fraction
    on a fine voxel grid whose slab edges are the base and apex planes, through the mesh stage's
    surface extraction, tetrahedralisation and tagging. Returns (skfem mesh, extra) as
    :func:`cardiocal.mesh.load_phantom_mesh` does; written to ``path`` (HDF5) if given."""
    import tempfile

    import SimpleITK as sitk

    from cardiocal.io import Meta
    from cardiocal.mesh import load_phantom_mesh
    from cardiocal.mesh.store import PhantomMesh
    from cardiocal.mesh.surface import body_surface
    from cardiocal.mesh.tetra import MeshSize, tetrahedralize
    from cardiocal.synth.phantom import PhantomGeometry

    geometry = PhantomGeometry.from_truth(truth)
    half_width = 1.1 * max(
        geometry.lv_radii_mm[0], geometry.rv_offset_x_mm + geometry.rv_radii_mm[0]
    )
    x = np.arange(-half_width, half_width, voxel_mm) + 0.5 * voxel_mm
    z = np.arange(geometry.apex_z_mm, geometry.base_z_mm, voxel_mm) + 0.5 * voxel_mm
    centres = np.stack(np.meshgrid(x, x, z, indexing="ij"), axis=-1)  # (x, y, z, 3)
    fraction = geometry.fraction("solid", centres, np.full(3, voxel_mm), (3, 3, 3))
    level = np.transpose(fraction - 0.5, (2, 1, 0))  # (z, y, x), > 0 in the body
    reference = sitk.GetImageFromArray(level.astype(np.float32))
    reference.SetSpacing((voxel_mm,) * 3)
    reference.SetOrigin((float(x[0]), float(x[0]), float(z[0])))
    surface = body_surface(level, reference, 0.0, voxel_mm, source="truth geometry")
    mesh = PhantomMesh.tagged(
        tetrahedralize(surface, MeshSize(element_size_mm)),
        surface.base_z_mm,
        surface.apex_z_mm,
        "truth geometry",
    )
    with tempfile.TemporaryDirectory() as tmp:
        target = Path(path) if path is not None else Path(tmp) / "truth_mesh.h5"
        mesh.write_h5(
            target, Meta(params={"element_size_mm": element_size_mm, "voxel_mm": voxel_mm})
        )
        return load_phantom_mesh(target)


def _truth_case_files(
    mesh: MeshTet2, truth: dict[str, Any], case: str, points: np.ndarray, truth_run_dir: Path
) -> list[Path]:
    """Run one case of the truth model and write its marker positions (CSV) and its displacement at
    the tagged slice's ``points`` (HDF5)."""
    from cardiocal.io import atomic_hdf5, put_dataset

    run = simulate_truth(mesh, truth, case, options=Options(progress=True))
    path = truth_run_dir / f"case_{case}_positions.csv"
    write_positions_csv(path, *marker_positions_at_frames(run, truth))
    displacement, keep = sample_slice(run.solution, points)
    slice_path = truth_run_dir / f"case_{case}_slice.h5"
    with atomic_hdf5(slice_path) as handle:
        put_dataset(handle, "time_s", run.time_s, "s")
        put_dataset(handle, "reference_mm", points[keep], "mm", "wall points of the tagged slice")
        dataset = handle.create_dataset(
            "displacement_mm",
            data=np.concatenate([np.zeros((1,) + displacement.shape[1:]), displacement]).astype(
                np.float32
            ),
            compression="gzip",
        )
        dataset.attrs["units"] = "mm"
    return [path, slice_path]


def synthesize(
    truth: dict[str, Any], raw_dir: Path, seed: int, truth_run_dir: Path = TRUTH_RUN_DIR
) -> list[Path]:
    """Recompute the committed truth run (slow): marker positions of every case at the camera
    frames, into ``truth_run_dir``, one process per case (at most the machine's cores). The raw
    camera files are then written by the ``markers`` stage. ``raw_dir`` and ``seed`` are unused:
    the truth run is noise-free."""
    import os
    from concurrent.futures import ProcessPoolExecutor

    mesh, _ = truth_mesh(truth, float(truth["truth_run"]["element_size_mm"]))
    points = slice_points(truth)
    cases = sorted(truth["apex_motion"]["cases"])
    with ProcessPoolExecutor(max_workers=max(1, min(len(cases), os.cpu_count() or 1))) as pool:
        done = [
            pool.submit(_truth_case_files, mesh, truth, case, points, truth_run_dir)
            for case in cases
        ]
        return [path for job in done for path in job.result()]
