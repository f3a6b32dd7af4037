"""The tagged 10-node phantom mesh: HDF5 file, ParaView export, import of a user's mesh, skfem.

``results/mesh/phantom.h5``::

    /nodes_mm             (N, 3)  node coordinates, mm
    /tetra10              (E, 10) connectivity, meshio/VTK order (see cardiocal.mesh.tags)
    /boundaries/<tag>     (F, 6)  triangle6 facets, normal out of the solid; tags in TAGS
    /caps/<lv|rv>_loop    (2n,)   cavity opening on the base plane: corner, edge node, ...
                                  (CCW from +z)
    attrs base_z_mm, apex_z_mm, source
    /meta                 provenance (cardiocal.io.Meta) and ``layout`` = :data:`LAYOUT`

:func:`load_phantom_mesh` gives the skfem ``MeshTet2`` with ``mesh.boundaries[tag]`` (facet
indices). skfem renumbers the nodes (corners first, then one node per edge in its own edge order);
``extra`` holds everything in skfem's numbering (indices into ``mesh.doflocs``).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import meshio
import numpy as np
from scipy.spatial import cKDTree

from cardiocal.errors import InputError
from cardiocal.io import Meta, atomic_hdf5, atomic_path, open_hdf5, put_dataset
from cardiocal.mesh.measure import cavity_volume_ml, solid_volume_ml
from cardiocal.mesh.tags import TAGS, cap_loop, classify

#: the store and version written to /meta (checked by the reader)
LAYOUT = "cardiocal.phantom_mesh/2"

CAVITIES = {"lv": "lv_endo", "rv": "rv_endo"}


@dataclass
class PhantomMesh:
    """Nodes (mm), tetra10 connectivity, tagged triangle6 facets and cavity loops."""

    nodes_mm: np.ndarray
    tetra10: np.ndarray
    boundaries: dict[str, np.ndarray]
    caps: dict[str, np.ndarray]
    base_z_mm: float
    apex_z_mm: float
    source: str = "segmentation"

    @classmethod
    def tagged(
        cls, mesh: meshio.Mesh, base_z_mm: float, apex_z_mm: float, source: str = "segmentation"
    ) -> PhantomMesh:
        """Tag the boundary of a ``tetra10`` mesh from the geometry
        (:func:`cardiocal.mesh.tags.classify`)."""
        points = np.asarray(mesh.points, float)[:, :3]
        tetra10 = np.asarray(mesh.cells_dict["tetra10"], np.int64)
        boundaries = classify(points, tetra10, base_z_mm, apex_z_mm, source)
        return cls.with_caps(points, tetra10, boundaries, base_z_mm, apex_z_mm, source)

    @classmethod
    def with_caps(cls, points, tetra10, boundaries, base_z_mm, apex_z_mm, source) -> PhantomMesh:
        caps = {
            cavity: cap_loop(points, boundaries[tag], source, tag)
            for cavity, tag in CAVITIES.items()
        }
        return cls(points, tetra10, boundaries, caps, float(base_z_mm), float(apex_z_mm), source)

    def volumes_ml(self, points: np.ndarray | None = None) -> dict[str, float]:
        """Solid and cavity volumes (mL) at ``points`` (default: the reference nodes)."""
        x = self.nodes_mm if points is None else points
        out = {"solid": solid_volume_ml(x, np.concatenate([self.boundaries[t] for t in TAGS]))}
        for cavity, tag in CAVITIES.items():
            out[f"{cavity}_cavity"] = cavity_volume_ml(x, self.boundaries[tag], self.caps[cavity])
        return out

    def to_meshio(self) -> meshio.Mesh:
        """Tetra10 + one triangle6 block per tag, with ``tag`` cell data (0 volume, 1..5 = TAGS)
        and cell sets."""
        cells = [("tetra10", self.tetra10)] + [("triangle6", self.boundaries[t]) for t in TAGS]
        codes = [np.zeros(len(self.tetra10), np.int32)] + [
            np.full(len(self.boundaries[t]), i + 1, np.int32) for i, t in enumerate(TAGS)
        ]
        empty = np.array([], dtype=np.int64)
        sets = {
            t: [empty] + [np.arange(len(self.boundaries[s])) if s == t else empty for s in TAGS]
            for t in TAGS
        }
        return meshio.Mesh(self.nodes_mm, cells, cell_data={"tag": codes}, cell_sets=sets)

    def write_h5(self, path: str | Path, meta: Meta) -> None:
        with atomic_hdf5(path, meta, LAYOUT) as h5:
            put_dataset(h5, "nodes_mm", self.nodes_mm, "mm", "node coordinates (phantom frame)")
            put_dataset(
                h5, "tetra10", self.tetra10, "1", "10-node tetrahedra, meshio/VTK node order"
            )
            group = h5.create_group("boundaries")
            for tag in TAGS:
                put_dataset(
                    group,
                    tag,
                    self.boundaries[tag],
                    "1",
                    "triangle6 facets, normal out of the solid",
                )
            caps = h5.create_group("caps")
            for cavity, loop in self.caps.items():
                put_dataset(
                    caps,
                    f"{cavity}_loop",
                    loop,
                    "1",
                    "cavity opening on the base plane, CCW from +z",
                )
            h5.attrs["base_z_mm"] = self.base_z_mm
            h5.attrs["apex_z_mm"] = self.apex_z_mm
            h5.attrs["source"] = self.source

    @classmethod
    def read_h5(cls, path: str | Path) -> PhantomMesh:
        path = Path(path)
        with open_hdf5(path, LAYOUT) as h5:
            try:
                return cls(
                    nodes_mm=h5["nodes_mm"][...],
                    tetra10=h5["tetra10"][...],
                    boundaries={tag: h5["boundaries"][tag][...] for tag in TAGS},
                    caps={c: h5["caps"][f"{c}_loop"][...] for c in CAVITIES},
                    base_z_mm=float(h5.attrs["base_z_mm"]),
                    apex_z_mm=float(h5.attrs["apex_z_mm"]),
                    source=str(h5.attrs["source"]),
                )
            except KeyError as error:
                raise InputError(path, str(error), "missing dataset or attribute") from None


def export_vtu(mesh: PhantomMesh, path: str | Path) -> None:
    """Write the mesh with its ``tag`` cell data (0 volume, 1..5 = TAGS) as VTU for ParaView."""
    data = mesh.to_meshio()
    data.cell_sets = {}
    with atomic_path(path) as tmp:
        meshio.write(tmp, data, file_format="vtu")


def import_mesh(
    path: str | Path,
    tag_names: dict[str, str],
    base_z_mm: float | None = None,
    apex_z_mm: float | None = None,
) -> PhantomMesh:
    """A user's mesh in any format meshio reads, tagged by its physical groups or cell sets.

    ``tag_names`` maps each of TAGS to the name of a facet set in the file: a cell set (ABAQUS
    ``*ELSET``, XDMF/VTU sets), a gmsh physical group, or ``<key>-<value>`` for an integer cell-data
    array ``key`` (meshio ``cell_data_to_sets``). Linear tetrahedra are raised to 10-node ones
    (edge nodes at the midpoints). The base and apex planes default to the highest and lowest z.
    """
    path = Path(path)
    if not path.is_file():
        raise InputError(path, None, "file not found")
    try:
        data = meshio.read(path)
    except Exception as error:  # meshio raises many types
        raise InputError(path, None, f"not a mesh meshio reads: {error}") from None
    facet_sets = _facet_sets(data)
    points = np.asarray(data.points, float)
    if points.shape[1] != 3:
        raise InputError(path, "points", "need 3D coordinates")
    cells = data.cells_dict
    if "tetra10" in cells:
        tetra10 = np.asarray(cells["tetra10"], np.int64)
    elif "tetra" in cells:
        points, tetra10 = _elevate(points, np.asarray(cells["tetra"], np.int64))
    else:
        raise InputError(path, "cells", f"no tetrahedra (cell types: {', '.join(cells)})")
    lookup = _facet_lookup(points, tetra10)
    boundaries = {}
    for tag in TAGS:
        name = tag_names.get(tag, tag)
        if name not in facet_sets:
            raise InputError(
                path,
                f"tags.{tag}",
                f"no facet set named {name!r} "
                f"(file has: {', '.join(sorted(facet_sets)) or 'none'})",
            )
        corners = np.sort(facet_sets[name], axis=1)
        index = [lookup.get(tuple(c)) for c in corners.tolist()]
        if any(i is None for i in index):
            raise InputError(
                path, f"tags.{tag}", f"set {name!r} holds facets that are not on the mesh boundary"
            )
        boundaries[tag] = lookup["facets"][np.array(index)]
    z = points[:, 2]
    base = float(z.max()) if base_z_mm is None else base_z_mm
    apex = float(z.min()) if apex_z_mm is None else apex_z_mm
    return PhantomMesh.with_caps(points, tetra10, boundaries, base, apex, str(path))


def _facet_sets(data: meshio.Mesh) -> dict[str, np.ndarray]:
    """Name -> corner triples of the triangle/triangle6 cells in each named set of the file."""
    blocks = [
        (i, block) for i, block in enumerate(data.cells) if block.type in ("triangle", "triangle6")
    ]
    out: dict[str, list[np.ndarray]] = {}
    for name, per_block in (data.cell_sets or {}).items():
        for i, block in blocks:
            if i < len(per_block) and per_block[i] is not None and len(per_block[i]):
                out.setdefault(name, []).append(block.data[np.asarray(per_block[i], int), :3])
    physical = data.cell_data.get("gmsh:physical")
    if physical is not None:
        names = {int(v[0]): k for k, v in data.field_data.items() if len(v) > 1 and int(v[1]) == 2}
        for i, block in blocks:
            for code in np.unique(physical[i]):
                name = names.get(int(code), f"gmsh:physical-{int(code)}")
                out.setdefault(name, []).append(block.data[physical[i] == code, :3])
    for key, arrays in data.cell_data.items():
        if key.startswith("gmsh:") or not np.issubdtype(np.asarray(arrays[0]).dtype, np.integer):
            continue
        for i, block in blocks:
            for code in np.unique(arrays[i]):
                out.setdefault(f"{key}-{int(code)}", []).append(block.data[arrays[i] == code, :3])
    return {name: np.concatenate(parts) for name, parts in out.items()}


def _facet_lookup(points: np.ndarray, tetra10: np.ndarray) -> dict[Any, Any]:
    from cardiocal.mesh.tags import boundary_facets

    facets = boundary_facets(points, tetra10)
    lookup: dict[Any, Any] = {
        tuple(k): i for i, k in enumerate(np.sort(facets[:, :3], axis=1).tolist())
    }
    lookup["facets"] = facets
    return lookup


def _elevate(points: np.ndarray, tetra: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """10-node tetrahedra from 4-node ones, edge nodes at the edge midpoints."""
    pairs = [(0, 1), (1, 2), (0, 2), (0, 3), (1, 3), (2, 3)]
    edges = np.sort(np.concatenate([tetra[:, list(p)] for p in pairs]), axis=1)
    unique, inverse = np.unique(edges, axis=0, return_inverse=True)
    mids = 0.5 * (points[unique[:, 0]] + points[unique[:, 1]])
    edge_nodes = (len(points) + inverse.ravel()).reshape(len(pairs), len(tetra)).T
    return np.vstack([points, mids]), np.hstack([tetra, edge_nodes])


def load_phantom_mesh(path: str | Path = "results/mesh/phantom.h5"):
    """The phantom mesh as ``skfem.MeshTet2`` with boundaries TAGS, and ``extra``.

    ``extra`` (indices into ``mesh.doflocs``, skfem's node numbering):

    * ``facets6[tag]`` (F, 6) triangle6 facets, normal out of the solid;
    * ``caps[cavity]`` ordered loop nodes of the base opening of ``lv``/``rv``, CCW from +z;
    * ``node_of_file_node`` maps the file's node index to the ``mesh.doflocs`` column;
    * ``base_z_mm``, ``apex_z_mm``, ``volumes_ml`` (reference solid and cavity volumes).

    Cavity volume at current node positions ``x`` (N, 3) in doflocs order:
    ``cardiocal.mesh.cavity_volume_ml(x, extra["facets6"]["lv_endo"], extra["caps"]["lv"])``.
    """
    from skfem import MeshTet2

    stored = PhantomMesh.read_h5(path)
    skmesh = MeshTet2(stored.nodes_mm.T.copy(), stored.tetra10.T.copy())
    distance, node_map = cKDTree(skmesh.doflocs.T).query(stored.nodes_mm)
    if distance.max() > 1e-9 * max(1.0, float(np.ptp(stored.nodes_mm))):
        raise InputError(
            path, "nodes_mm", "duplicate or unused nodes: cannot map to the skfem mesh"
        )
    facet_index = {tuple(f): i for i, f in enumerate(skmesh.facets.T.tolist())}
    boundaries, facets6 = {}, {}
    for tag in TAGS:
        local = node_map[stored.boundaries[tag]]
        corners = np.sort(local[:, :3], axis=1)
        boundaries[tag] = np.array(
            [facet_index[tuple(c)] for c in corners.tolist()], dtype=np.int64
        )
        facets6[tag] = local
    mesh = skmesh.with_boundaries(boundaries)
    extra = {
        "facets6": facets6,
        "caps": {c: node_map[loop] for c, loop in stored.caps.items()},
        "node_of_file_node": node_map,
        "base_z_mm": stored.base_z_mm,
        "apex_z_mm": stored.apex_z_mm,
        "volumes_ml": stored.volumes_ml(),
    }
    return mesh, extra
