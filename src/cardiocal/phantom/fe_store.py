"""The simulated phantom case (``results/fe/case_<X>.h5``): the one module that writes and reads it.

    /attrs         shear_modulus_kpa, base, apex_attachment, newton_iterations, cutbacks,
                   factorisations
    /time_s                                  (n + 1,) the reference state first
    /markers/      ids, reference_mm, displacement_mm (time, marker, [u, v, w])
    /cavities/     <name>_volume_mm3, <name>_change_percent (Zhu 2014 eq. 13)
    /wall_volume_mm3, /apex_slip_mm          (n + 1,)
    /quality/      min_node_jacobian, min_node_jacobian_centroid_mm
    /fields/<label>/     green_lagrange, cauchy_kpa (element centroids), displacement_mm (P2 nodes);
                         attrs time_s; labels "extension" (min w) and "compression" (max w)
    /paths/<name>/       points_mm, transmural_fraction, <label>/E_<rr|tt|zz|rt|rz|tz>
    /solution/           time_s, displacement_mm, pressure_kpa (reference state first),
                         relative_residuals
    /meta          provenance (cardiocal.io.Meta) and ``layout`` = :data:`LAYOUT`

Later rules (markers comparison, tagged-MRI strains), the figures and the report's captions take a
:class:`PhantomCase`; none of them opens the file.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

import h5py
import numpy as np

from cardiocal.errors import InputError
from cardiocal.io import (
    Meta,
    atomic_hdf5,
    open_hdf5,
    put_dataset,
    read_attribute,
    read_dataset,
)
from cardiocal.phantom.simulate import PhantomRun

LAYOUT = "cardiocal.phantom_fe_case/2"
#: the six cylindrical Green strain components of a transmural path, each with its (row, column)
#: in the tensor of (r, theta, z) components
CYLINDRICAL_INDEX = {
    "rr": (0, 0),
    "tt": (1, 1),
    "zz": (2, 2),
    "rt": (0, 1),
    "rz": (0, 2),
    "tz": (1, 2),
}
CYLINDRICAL = tuple(CYLINDRICAL_INDEX)
#: the report states: the largest extension and the largest compression of the apex plane
REPORT_STATES = ("extension", "compression")


@dataclass(frozen=True)
class ReportState:
    """The fields at one report state: Green strain and Cauchy stress (kPa) at the element
    centroids (n_elements, 3, 3), displacement (mm) at the P2 nodes (mesh.doflocs order)."""

    time_s: float
    green_lagrange: np.ndarray
    cauchy_kpa: np.ndarray
    displacement_mm: np.ndarray


@dataclass(frozen=True)
class TransmuralPath:
    """Points across the wall, endocardium (fraction 0) to epicardium (1), and the cylindrical
    Green strains there at each report state: ``strain[label][component]`` (n_points,)."""

    points_mm: np.ndarray  # (n_points, 3)
    transmural_fraction: np.ndarray
    time_s: Mapping[str, float]
    strain: Mapping[str, Mapping[str, np.ndarray]]

    @property
    def thickness_mm(self) -> float:
        return float(np.linalg.norm(self.points_mm[-1] - self.points_mm[0]))


@dataclass(frozen=True)
class StoredStates:
    """The converged states at every step, the reference state first, for post-processing (the
    tagged-MRI strains): P2 displacement (mm), P1 pressure (kPa), and the converged relative
    residuals (|R_u| / internal-force norm, |R_p| / wall volume) of each solved step."""

    time_s: np.ndarray
    displacement_mm: np.ndarray  # (n + 1, n_nodes, 3)
    pressure_kpa: np.ndarray  # (n + 1, n_vertices)
    relative_residuals: np.ndarray  # (n, 2)

    def solution(self, mesh, shear_modulus_kpa: float, source: str | Path | None = None):
        """Every stored state, the reference state first, as a :class:`cardiocal.fe.Solution` on
        ``mesh`` (for post-processing at any time of the cycle, t = 0 included); one line naming
        ``source`` if the mesh is not the one simulated."""
        from cardiocal.fe import NeoHookean, Solution
        from cardiocal.fe.assembly import MixedSpace

        space = MixedSpace(mesh)
        if self.displacement_mm.shape[1] != space.n_nodes:
            raise InputError(
                source,
                "solution/displacement_mm",
                f"{self.displacement_mm.shape[1]} nodes, the mesh has {space.n_nodes}",
            )
        return Solution(
            space,
            NeoHookean(shear_modulus_kpa),
            None,
            self.time_s,
            self.displacement_mm,
            self.pressure_kpa,
            np.zeros_like(self.displacement_mm),
        )


@dataclass(frozen=True)
class PhantomCase:
    """One simulated case (Zhu 2014, sections 4.2.3-5.3); layout in the module docstring.

    ``run`` holds the markers (and, right after the simulation, the live solution);
    ``cavity_volume_mm3``, ``wall_volume_mm3``, ``apex_slip_mm``, ``min_node_jacobian`` and its
    element's reference centroid are per state, the reference state first.
    """

    shear_modulus_kpa: float
    base: str
    apex_attachment: str
    run: PhantomRun
    cavity_volume_mm3: Mapping[str, np.ndarray]
    wall_volume_mm3: np.ndarray
    apex_slip_mm: np.ndarray
    min_node_jacobian: np.ndarray
    min_node_jacobian_centroid_mm: np.ndarray
    fields: Mapping[str, ReportState]
    paths: Mapping[str, TransmuralPath]
    states: StoredStates | None
    newton_iterations: int
    cutbacks: int
    factorisations: int

    @property
    def time_s(self) -> np.ndarray:
        return self.run.time_s

    def volume_change_percent(self, cavity: str) -> np.ndarray:
        """100 (V - V_0) / V_0 of a cavity at every state (Zhu 2014 eq. 13)."""
        volume = self.cavity_volume_mm3[cavity]
        return 100.0 * (volume - volume[0]) / volume[0]

    def volume_change_range(self) -> dict[str, dict[str, float]]:
        """Min and max over the cycle of each cavity's volume change (%)."""
        return {
            name: {
                "min": float(self.volume_change_percent(name).min()),
                "max": float(self.volume_change_percent(name).max()),
            }
            for name in self.cavity_volume_mm3
        }

    def write(self, path: str | Path, meta: Meta) -> None:
        """Write the case atomically (layout in the module docstring)."""
        with atomic_hdf5(path, meta, LAYOUT) as handle:
            _write_case(handle, self)

    @classmethod
    def read(cls, path: str | Path, states: bool = False) -> PhantomCase:
        """Read a case, checking its layout, every dataset's presence, units and shape; the stored
        states (large) only if ``states``."""
        path = Path(path)
        with open_hdf5(path, LAYOUT) as handle:
            return _read_case(path, handle, states)


def _write_case(handle: h5py.File, case: PhantomCase) -> None:
    for name in ("shear_modulus_kpa", "base", "apex_attachment"):
        handle.attrs[name] = getattr(case, name)
    for name in ("newton_iterations", "cutbacks", "factorisations"):
        handle.attrs[name] = getattr(case, name)
    run = case.run
    put_dataset(handle, "time_s", run.time_s, "s")
    markers = handle.create_group("markers")
    put_dataset(markers, "ids", np.array(run.marker_ids), "1")
    put_dataset(markers, "reference_mm", run.marker_reference_mm, "mm")
    put_dataset(
        markers, "displacement_mm", run.marker_displacement_mm, "mm", "(time, marker, [u, v, w])"
    )
    cavities = handle.create_group("cavities")
    for name, volume in case.cavity_volume_mm3.items():
        put_dataset(cavities, f"{name}_volume_mm3", volume, "mm^3")
        put_dataset(
            cavities,
            f"{name}_change_percent",
            case.volume_change_percent(name),
            "%",
            "Zhu 2014 eq. 13",
        )
    put_dataset(
        handle,
        "wall_volume_mm3",
        case.wall_volume_mm3,
        "mm^3",
        "int J dV: constant for an incompressible wall",
    )
    put_dataset(
        handle,
        "apex_slip_mm",
        case.apex_slip_mm,
        "mm",
        "largest |u - g| of the apex-face nodes from the disk's eq. 1 motion",
    )
    quality = handle.create_group("quality")
    quality.attrs["description"] = (
        "J = det F at every element's 10 nodes and centroid (cardiocal.fe.post.node_jacobians): "
        "J <= 0 is an element folded between the solver's quadrature points"
    )
    put_dataset(
        quality,
        "min_node_jacobian",
        case.min_node_jacobian,
        "1",
        "smallest J of the step (reference state first)",
    )
    put_dataset(
        quality,
        "min_node_jacobian_centroid_mm",
        case.min_node_jacobian_centroid_mm,
        "mm",
        "reference centroid of the element of the smallest J",
    )
    for label, state in case.fields.items():
        group = handle.create_group(f"fields/{label}")
        group.attrs["time_s"] = state.time_s
        put_dataset(group, "green_lagrange", state.green_lagrange, "1")
        put_dataset(group, "cauchy_kpa", state.cauchy_kpa, "kPa")
        put_dataset(
            group,
            "displacement_mm",
            state.displacement_mm,
            "mm",
            "at the P2 nodes (mesh.doflocs order)",
        )
    for name, path in case.paths.items():
        group = handle.create_group(f"paths/{name}")
        put_dataset(group, "points_mm", path.points_mm, "mm")
        put_dataset(
            group,
            "transmural_fraction",
            path.transmural_fraction,
            "1",
            f"endo 0 to epi 1 over {path.thickness_mm:.2f} mm",
        )
        for label, components in path.strain.items():
            sub = group.create_group(label)
            sub.attrs["time_s"] = path.time_s[label]
            for component, values in components.items():
                put_dataset(sub, f"E_{component}", values, "1")
    if case.states is not None:
        stored = handle.create_group("solution")
        stored.attrs["description"] = (
            "converged states at every step (reference state first), for post-processing"
        )
        put_dataset(stored, "time_s", case.states.time_s, "s")
        for name, data, units in (
            ("displacement_mm", case.states.displacement_mm, "mm"),
            ("pressure_kpa", case.states.pressure_kpa, "kPa"),
        ):
            stored.create_dataset(name, data=data, compression="gzip").attrs["units"] = units
        put_dataset(
            stored,
            "relative_residuals",
            case.states.relative_residuals,
            "1",
            "converged |R_u| / internal-force norm and |R_p| / wall volume at each step "
            "(tolerance: phantom_fe.solver.relative_tolerance)",
        )


def _read_case(path: Path, handle: h5py.File, states: bool) -> PhantomCase:
    time_s = read_dataset(path, handle, "time_s", "s", (-1,))
    n = time_s.size
    markers = handle["markers"] if "markers" in handle else None
    if markers is None:
        raise InputError(path, "markers", "missing group")
    ids = tuple(int(i) for i in read_dataset(path, markers, "ids", "1", (-1,)))
    run = PhantomRun(
        time_s,
        ids,
        read_dataset(path, markers, "reference_mm", "mm", (len(ids), 3)),
        read_dataset(path, markers, "displacement_mm", "mm", (n, len(ids), 3)),
        solution=None,
    )
    cavities = handle.get("cavities", {})
    volumes = {
        key.removesuffix("_volume_mm3"): read_dataset(path, cavities, key, "mm^3", (n,))
        for key in cavities
        if key.endswith("_volume_mm3")
    }
    quality = handle.get("quality")
    if quality is None:
        raise InputError(path, "quality", "missing group")
    fields = {}
    for label in REPORT_STATES:
        where = f"fields/{label}"
        if where not in handle:
            raise InputError(path, where, "missing group")
        group = handle[where]
        fields[label] = ReportState(
            float(read_attribute(path, group, "time_s")),
            read_dataset(path, group, "green_lagrange", "1", (-1, 3, 3)),
            read_dataset(path, group, "cauchy_kpa", "kPa", (-1, 3, 3)),
            read_dataset(path, group, "displacement_mm", "mm", (-1, 3)),
        )
    paths = {}
    for name, group in handle.get("paths", {}).items():
        points = read_dataset(path, group, "points_mm", "mm", (-1, 3))
        strain, times = {}, {}
        for label in REPORT_STATES:
            if label not in group:
                raise InputError(path, f"paths/{name}/{label}", "missing group")
            times[label] = float(read_attribute(path, group[label], "time_s"))
            strain[label] = {
                c: read_dataset(path, group[label], f"E_{c}", "1", (len(points),))
                for c in CYLINDRICAL
            }
        paths[name] = TransmuralPath(
            points,
            read_dataset(path, group, "transmural_fraction", "1", (len(points),)),
            times,
            strain,
        )
    stored = None
    if states:
        if "solution" not in handle:
            raise InputError(path, "solution", "missing group (rerun simulate_phantom)")
        group = handle["solution"]
        stored_time = read_dataset(path, group, "time_s", "s", (-1,))
        stored = StoredStates(
            stored_time,
            read_dataset(path, group, "displacement_mm", "mm", (stored_time.size, -1, 3)),
            read_dataset(path, group, "pressure_kpa", "kPa", (stored_time.size, -1)),
            read_dataset(path, group, "relative_residuals", "1", (stored_time.size - 1, 2)),
        )
    return PhantomCase(
        shear_modulus_kpa=float(read_attribute(path, handle, "shear_modulus_kpa")),
        base=str(read_attribute(path, handle, "base")),
        apex_attachment=str(read_attribute(path, handle, "apex_attachment")),
        run=run,
        cavity_volume_mm3=volumes,
        wall_volume_mm3=read_dataset(path, handle, "wall_volume_mm3", "mm^3", (n,)),
        apex_slip_mm=read_dataset(path, handle, "apex_slip_mm", "mm", (n,)),
        min_node_jacobian=read_dataset(path, quality, "min_node_jacobian", "1", (n,)),
        min_node_jacobian_centroid_mm=read_dataset(
            path, quality, "min_node_jacobian_centroid_mm", "mm", (n, 3), finite=False
        ),  # the reference state has no element: NaN
        fields=fields,
        paths=paths,
        states=stored,
        newton_iterations=int(read_attribute(path, handle, "newton_iterations")),
        cutbacks=int(read_attribute(path, handle, "cutbacks")),
        factorisations=int(read_attribute(path, handle, "factorisations")),
    )
