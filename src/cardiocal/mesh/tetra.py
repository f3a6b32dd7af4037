"""Tetrahedralisation of a closed surface into 10-node tetrahedra with gmsh.

gmsh (Geuzaine & Remacle 2009) re-meshes the marching-cubes surface: ``classifySurfaces`` splits it
at sharp edges (the base and apex rims) into patches that it can reparametrise
(``forReparametrization``), ``createGeometry`` builds those parametrisations, the patches are
re-meshed at ``element_size_mm`` (Frontal-Delaunay), the volume is filled (Delaunay), optimised
(gmsh's tetrahedral and Netgen optimisers) and raised to order 2 with the boundary edge nodes on
the reparametrised surfaces (curved faces: straight-sided elements inscribed in the curved
cavities lose about 2 % of the cavity volumes at the default size). Where curving inverts an
element (a few at the sharp RV cavity tip) or nearly folds it (its smallest det(dx/dxi) below
``min_jacobian_ratio`` of the straight element's, :func:`jacobian_ratio`), its edge nodes are
moved back to the edge midpoints until every element passes. The result is read back through meshio,
which converts gmsh's 10-node ordering to meshio's (VTK's) ordering: corners 0-3, then edge nodes
(0,1), (1,2), (0,2), (0,3), (1,3), (2,3).
"""

from __future__ import annotations

import tempfile
from dataclasses import dataclass
from pathlib import Path

import meshio
import numpy as np

from cardiocal.errors import ConvergenceError
from cardiocal.mesh.surface import Surface


@dataclass(frozen=True)
class MeshSize:
    """Mesh-size preset (config ``mesh.presets.<name>``)."""

    element_size_mm: float
    feature_angle_deg: float = 60.0
    min_jacobian_ratio: float = (
        0.0  # straighten curved elements at or below this (0: only inverted ones)
    )


def tetrahedralize(surface: Surface, size: MeshSize, threads: int = 1) -> meshio.Mesh:
    """10-node tetrahedral mesh (meshio ``tetra10``) of the volume enclosed by ``surface``."""
    import gmsh

    initialized = gmsh.isInitialized()
    if not initialized:
        gmsh.initialize(interruptible=False)
    try:
        gmsh.option.setNumber("General.Verbosity", 1)
        gmsh.option.setNumber("General.NumThreads", threads)
        gmsh.model.add("phantom")
        gmsh.model.addDiscreteEntity(2, 1)
        node_tags = np.arange(1, len(surface.vertices) + 1)
        gmsh.model.mesh.addNodes(2, 1, node_tags, surface.vertices.ravel())
        gmsh.model.mesh.addElementsByType(1, 2, [], (surface.triangles + 1).ravel())
        gmsh.model.mesh.classifySurfaces(np.radians(size.feature_angle_deg), True, True, np.pi)
        gmsh.model.mesh.createGeometry()
        surfaces = [tag for _, tag in gmsh.model.getEntities(2)]
        loop = gmsh.model.geo.addSurfaceLoop(surfaces)
        gmsh.model.geo.addVolume([loop])
        gmsh.model.geo.synchronize()
        gmsh.option.setNumber("Mesh.MeshSizeMax", size.element_size_mm)
        gmsh.option.setNumber("Mesh.MeshSizeMin", 0.25 * size.element_size_mm)
        gmsh.option.setNumber("Mesh.MeshSizeFromCurvature", 0)
        gmsh.option.setNumber("Mesh.MeshSizeExtendFromBoundary", 1)
        gmsh.option.setNumber("Mesh.Algorithm", 6)
        gmsh.option.setNumber("Mesh.Algorithm3D", 1)
        gmsh.option.setNumber("Mesh.Optimize", 1)
        gmsh.option.setNumber("Mesh.OptimizeNetgen", 1)
        gmsh.option.setNumber("Mesh.ElementOrder", 2)
        gmsh.option.setNumber("Mesh.SecondOrderLinear", 0)
        gmsh.option.setNumber("Mesh.HighOrderOptimize", 0)
        try:
            gmsh.model.mesh.generate(3)
        except Exception as error:  # gmsh raises a bare Exception
            raise ConvergenceError(f"gmsh tetrahedralisation failed: {error}") from None
        with tempfile.TemporaryDirectory() as folder:
            path = Path(folder) / "phantom.msh"
            gmsh.option.setNumber("Mesh.SaveAll", 1)
            gmsh.option.setNumber("Mesh.MshFileVersion", 4.1)
            gmsh.write(str(path))
            mesh = meshio.read(path)
    finally:
        gmsh.model.remove()
        if not initialized:
            gmsh.finalize()
    if "tetra10" not in mesh.cells_dict:
        raise ConvergenceError("gmsh produced no 10-node tetrahedra")
    tets = mesh.cells_dict["tetra10"]
    used, inverse = np.unique(tets, return_inverse=True)
    tets = inverse.reshape(tets.shape)
    points = straighten_distorted(
        np.asarray(mesh.points[used], float), tets, size.min_jacobian_ratio
    )
    return meshio.Mesh(points, [("tetra10", tets)])


#: edges of the tetra10 (VTK order): node 4 + k sits on edge EDGES[k]
EDGES = ((0, 1), (1, 2), (0, 2), (0, 3), (1, 3), (2, 3))


def _shape_gradients(bary: np.ndarray) -> np.ndarray:
    """Reference gradients (q, 10, 3) of the tetra10 shape functions at barycentric points (q, 4):
    corners N_i = L_i (2 L_i - 1), edge nodes N_ij = 4 L_i L_j, with L_0 = 1 - xi - eta - zeta."""
    d_l = np.array([[-1.0, -1.0, -1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]])
    grads = np.zeros((len(bary), 10, 3))
    for i in range(4):
        grads[:, i] = (4.0 * bary[:, i] - 1.0)[:, None] * d_l[i]
    for k, (i, j) in enumerate(EDGES):
        grads[:, 4 + k] = 4.0 * (bary[:, j, None] * d_l[i] + bary[:, i, None] * d_l[j])
    return grads


def jacobian_minimum(points: np.ndarray, tets: np.ndarray) -> np.ndarray:
    """Smallest det(dx/dxi) of each tetra10 over its 10 nodes, centroid and 4 inner points."""
    corners = np.eye(4)
    mids = np.array([(corners[i] + corners[j]) / 2 for i, j in EDGES])
    a, b = 0.5854101966249685, 0.1381966011250105
    inner = np.array([[a, b, b, b], [b, a, b, b], [b, b, a, b], [b, b, b, a]])
    bary = np.vstack([corners, mids, [[0.25] * 4], inner])
    grads = _shape_gradients(bary)
    jac = np.einsum("ead,qak->eqdk", points[tets], grads)
    return np.linalg.det(jac).min(axis=1)


def jacobian_ratio(points: np.ndarray, tets: np.ndarray) -> np.ndarray:
    """Smallest det(dx/dxi) of each tetra10 (:func:`jacobian_minimum`) over that of its
    straight-sided tetrahedron, det = 6 V: 1 for straight edges, 0 where curving folds the map at a
    point, negative where it inverts it (and for an inverted straight element)."""
    corners = points[tets[:, :4]]
    edges = corners[:, 1:] - corners[:, :1]
    six_volumes = np.einsum("ij,ij->i", edges[:, 0], np.cross(edges[:, 1], edges[:, 2]))
    return np.where(
        six_volumes > 0,
        jacobian_minimum(points, tets) / np.where(six_volumes > 0, six_volumes, 1.0),
        -np.inf,
    )


def straighten_distorted(
    points: np.ndarray, tets: np.ndarray, min_ratio: float = 0.0, rounds: int = 20
) -> np.ndarray:
    """Move the edge nodes of elements whose :func:`jacobian_ratio` is at most ``min_ratio`` to
    their edge midpoints, until none is left.

    ``min_ratio = 0`` straightens the inverted elements only. A small positive ratio is an element
    whose curved map nearly folds at a corner: its inverse map there multiplies every displacement
    gradient, so the element folds under a load its neighbours carry, between the solver's
    quadrature points (:func:`cardiocal.fe.post.node_jacobians`)."""
    points = points.copy()
    for _ in range(rounds):
        bad = np.flatnonzero(jacobian_ratio(points, tets) <= min_ratio)
        if bad.size == 0:
            return points
        for k, (i, j) in enumerate(EDGES):
            t = tets[bad]
            points[t[:, 4 + k]] = 0.5 * (points[t[:, i]] + points[t[:, j]])
    raise ConvergenceError(
        f"{bad.size} tetrahedra keep a Jacobian "
        f"ratio <= {min_ratio} after straightening their edges"
    )
