"""Curved 10-node test geometries built with gmsh: solid cylinder, thick-walled tube, beam.

Each builder returns a scikit-fem :class:`skfem.MeshTet2` whose mid-side nodes lie on the curved
CAD surfaces (gmsh ``setOrder(2)`` on OpenCASCADE geometry), with named boundary facets in
``mesh.boundaries[name]`` (indices into ``mesh.facets``), the same object the skfem/meshio import
of a tagged ``tetra10`` mesh gives. Coordinates are in mm; the cylinder axes are the z axis and the
bodies occupy ``0 <= z <= length_mm``.

Boundary names
    solid cylinder: ``bottom`` (z = 0), ``top`` (z = L), ``lateral``
    tube:           ``bottom``, ``top``, ``inner``, ``outer``
    beam:           ``xmin``, ``xmax``, ``ymin``, ``ymax``, ``zmin``, ``zmax``
"""

from __future__ import annotations

from collections.abc import Callable

import gmsh
import numpy as np
from skfem import MeshTet2

from cardiocal.errors import InputError

# gmsh 10-node tetrahedron: edge nodes (01, 12, 20, 30, 32, 31);
# scikit-fem / VTK: (01, 12, 02, 03, 13, 23)
_GMSH_TET10_TO_SKFEM = np.array([0, 1, 2, 3, 4, 5, 6, 7, 9, 8])
_TET10 = 11
_TRIANGLE6 = 9


def solid_cylinder(radius_mm: float, length_mm: float, h_mm: float) -> MeshTet2:
    """Solid circular cylinder of radius ``radius_mm`` along z from 0 to ``length_mm``."""
    _require_positive(radius_mm=radius_mm, length_mm=length_mm, h_mm=h_mm)

    def build() -> dict[str, list[int]]:
        volume = gmsh.model.occ.addCylinder(0, 0, 0, 0, 0, length_mm, radius_mm)
        gmsh.model.occ.synchronize()
        return _classify_faces(volume, length_mm, radius_mm, inner_radius_mm=None)

    return _mesh(build, h_mm)


def thick_tube(
    inner_radius_mm: float, outer_radius_mm: float, length_mm: float, h_mm: float
) -> MeshTet2:
    """Hollow cylinder (inner and outer radius) along z from 0 to ``length_mm``."""
    _require_positive(inner_radius_mm=inner_radius_mm, length_mm=length_mm, h_mm=h_mm)
    if outer_radius_mm <= inner_radius_mm:
        raise InputError(
            None,
            "outer_radius_mm",
            f"must exceed inner_radius_mm={inner_radius_mm}, got {outer_radius_mm}",
        )

    def build() -> dict[str, list[int]]:
        outer = gmsh.model.occ.addCylinder(0, 0, 0, 0, 0, length_mm, outer_radius_mm)
        inner = gmsh.model.occ.addCylinder(0, 0, 0, 0, 0, length_mm, inner_radius_mm)
        result, _ = gmsh.model.occ.cut([(3, outer)], [(3, inner)])
        gmsh.model.occ.synchronize()
        return _classify_faces(
            result[0][1], length_mm, outer_radius_mm, inner_radius_mm=inner_radius_mm
        )

    return _mesh(build, h_mm)


def beam(lx_mm: float, ly_mm: float, lz_mm: float, h_mm: float) -> MeshTet2:
    """Rectangular box ``[0, lx] x [0, ly] x [0, lz]`` (straight-sided, P2 nodes at
    edge midpoints)."""
    _require_positive(lx_mm=lx_mm, ly_mm=ly_mm, lz_mm=lz_mm, h_mm=h_mm)

    def build() -> dict[str, list[int]]:
        volume = gmsh.model.occ.addBox(0, 0, 0, lx_mm, ly_mm, lz_mm)
        gmsh.model.occ.synchronize()
        faces: dict[str, list[int]] = {}
        extent = (lx_mm, ly_mm, lz_mm)
        for _, tag in gmsh.model.getBoundary([(3, volume)], oriented=False):
            centre = np.asarray(gmsh.model.occ.getCenterOfMass(2, tag))
            for axis, name in enumerate("xyz"):
                if abs(centre[axis]) < 1e-9 * extent[axis]:
                    faces.setdefault(f"{name}min", []).append(tag)
                elif abs(centre[axis] - extent[axis]) < 1e-9 * extent[axis]:
                    faces.setdefault(f"{name}max", []).append(tag)
        return faces

    return _mesh(build, h_mm)


def _require_positive(**values: float) -> None:
    for name, value in values.items():
        if not (np.isfinite(value) and value > 0):
            raise InputError(None, name, f"must be a positive number, got {value}")


def _classify_faces(
    volume: int, length_mm: float, outer_radius_mm: float, inner_radius_mm: float | None
) -> dict[str, list[int]]:
    """Name the faces of a cylinder or tube by their centre of mass and radius."""
    faces: dict[str, list[int]] = {}
    for _, tag in gmsh.model.getBoundary([(3, volume)], oriented=False):
        x, y, z = gmsh.model.occ.getCenterOfMass(2, tag)
        if abs(z) < 1e-9 * length_mm:
            name = "bottom"
        elif abs(z - length_mm) < 1e-9 * length_mm:
            name = "top"
        elif inner_radius_mm is None:
            name = "lateral"
        else:
            # centre of mass of a full cylindrical surface lies on the axis; use a
            # point on it instead
            point = gmsh.model.getValue(2, tag, [0.0, 0.0])
            radius = float(np.hypot(point[0], point[1]))
            name = (
                "inner"
                if abs(radius - inner_radius_mm) < abs(radius - outer_radius_mm)
                else "outer"
            )
        faces.setdefault(name, []).append(tag)
    return faces


def _mesh(build: Callable[[], dict[str, list[int]]], h_mm: float) -> MeshTet2:
    """Run gmsh on the geometry ``build`` creates; return a MeshTet2 with named boundaries."""
    gmsh.initialize(interruptible=False)
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.option.setNumber("General.NumThreads", 1)
        gmsh.model.add("primitive")
        faces = build()
        gmsh.option.setNumber("Mesh.MeshSizeMin", h_mm)
        gmsh.option.setNumber("Mesh.MeshSizeMax", h_mm)
        gmsh.option.setNumber("Mesh.MeshSizeFromCurvature", 0)
        gmsh.option.setNumber("Mesh.Algorithm3D", 1)
        gmsh.option.setNumber("Mesh.HighOrderOptimize", 1)
        gmsh.model.mesh.generate(3)
        gmsh.model.mesh.setOrder(2)
        node_tags, coords, _ = gmsh.model.mesh.getNodes()
        points = coords.reshape(-1, 3).T
        index = np.full(int(node_tags.max()) + 1, -1, dtype=np.int64)
        index[node_tags.astype(np.int64)] = np.arange(node_tags.size)
        _, tet_nodes = gmsh.model.mesh.getElementsByType(_TET10)
        tets = index[tet_nodes.astype(np.int64)].reshape(-1, 10)[:, _GMSH_TET10_TO_SKFEM].T
        face_vertices = {}
        for name, tags in faces.items():
            triangles = []
            for tag in tags:
                _, nodes = gmsh.model.mesh.getElementsByType(_TRIANGLE6, tag)
                triangles.append(index[nodes.astype(np.int64)].reshape(-1, 6)[:, :3])
            face_vertices[name] = np.vstack(triangles)
    finally:
        gmsh.finalize()
    mesh = MeshTet2(points, tets)
    # MeshTet2 numbers the vertex nodes 0..nv-1 in the order of their gmsh node index
    vertex_nodes = np.unique(tets[:4])
    return mesh.with_boundaries(
        {
            name: _facet_indices(mesh, np.searchsorted(vertex_nodes, tri))
            for name, tri in face_vertices.items()
        }
    )


def _facet_indices(mesh: MeshTet2, triangles: np.ndarray) -> np.ndarray:
    """Indices into ``mesh.facets`` of the triangles given by their three vertex indices."""
    n = np.int64(mesh.nvertices)
    facets = np.sort(mesh.facets, axis=0).astype(np.int64)
    facet_keys = (facets[0] * n + facets[1]) * n + facets[2]
    order = np.argsort(facet_keys)
    tri = np.sort(triangles, axis=1).astype(np.int64)
    keys = (tri[:, 0] * n + tri[:, 1]) * n + tri[:, 2]
    position = np.searchsorted(facet_keys, keys, sorter=order)
    found = order[np.minimum(position, order.size - 1)]
    if np.any(facet_keys[found] != keys):
        raise RuntimeError("gmsh surface triangles do not match the volume mesh facets")
    return np.sort(found).astype(np.int32)
