"""Tetrahedralisation of a closed surface into 10-node tetrahedra with gmsh.

gmsh (Geuzaine & Remacle 2009) re-meshes the marching-cubes surface: ``classifySurfaces`` splits it
at sharp edges (the base and apex rims) into patches that it can reparametrise
(``forReparametrization``), ``createGeometry`` builds those parametrisations, the patches are
re-meshed at ``element_size_mm`` (Frontal-Delaunay), the volume is filled (Delaunay), optimised
(gmsh's tetrahedral and Netgen optimisers) and raised to order 2 with the boundary edge nodes on
the reparametrised surfaces (curved faces: straight-sided elements inscribed in the curved
cavities lose about 2 % of the cavity volumes at the default size). Where curving inverts an
element (a few at the sharp RV cavity tip), its edge nodes are moved back to the edge midpoints
until every element has a positive Jacobian at its nodes and quadrature points. The result is read back through meshio, which converts gmsh's
10-node ordering to meshio's (VTK's) ordering: corners 0-3, then edge nodes (0,1), (1,2), (0,2),
(0,3), (1,3), (2,3).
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
    """Mesh-size preset (config ``mesh.presets.<name>``).

    ``rim_element_size_mm`` (None: a uniform mesh) is the element size at the apex rim, the edge
    where the driven apex plane meets the free epicardium. A rigid plate bonded to an
    incompressible body has a singular strain at that edge (the bonded-free wedge of linear
    elasticity), so the strain of the first element layer grows without bound as the mesh is
    refined, and fine meshes invert there before the extension peaks (measured: the 1.95 mm
    preset at w = -15 mm of -22). Meshing the rim at a size known to carry the cycle, grading to
    ``element_size_mm`` over ``rim_grading_mm``, regularises the singularity at a fixed length
    scale while the rest of the body is refined.
    """

    element_size_mm: float
    feature_angle_deg: float = 60.0
    rim_element_size_mm: float | None = None
    rim_grading_mm: float = 10.0


def tetrahedralize(surface: Surface, size: MeshSize, threads: int = 1) -> meshio.Mesh:
    """10-node tetrahedral mesh (meshio ``tetra10``) of the volume enclosed by ``surface``
    (graded towards the apex rim if ``size.rim_element_size_mm`` is set)."""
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
        largest_mm = size.element_size_mm if size.rim_element_size_mm is None else max(size.element_size_mm, size.rim_element_size_mm)
        if size.rim_element_size_mm is not None:
            _grade_towards_apex_rim(surface.apex_z_mm, size)
        gmsh.option.setNumber("Mesh.MeshSizeMax", largest_mm)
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
    points = straighten_inverted(np.asarray(mesh.points[used], float), tets)
    return meshio.Mesh(points, [("tetra10", tets)])


def _grade_towards_apex_rim(apex_z_mm: float, size: MeshSize) -> None:
    """Background size field of the open gmsh model: ``rim_element_size_mm`` on the apex rim
    curves (the classified curves lying in the apex plane), ``element_size_mm`` from
    ``rim_grading_mm`` away, linear in between (gmsh Distance and Threshold fields)."""
    import gmsh

    tolerance_mm = 1e-3 * size.element_size_mm
    rim = []
    for _, tag in gmsh.model.getEntities(1):
        _, _, z_low, _, _, z_high = gmsh.model.getBoundingBox(1, tag)
        if abs(z_low - apex_z_mm) < tolerance_mm and abs(z_high - apex_z_mm) < tolerance_mm:
            rim.append(tag)
    if not rim:
        raise ConvergenceError(f"no classified surface edge lies in the apex plane z = {apex_z_mm:g} mm to grade the mesh towards")
    distance = gmsh.model.mesh.field.add("Distance")
    gmsh.model.mesh.field.setNumbers(distance, "CurvesList", rim)
    gmsh.model.mesh.field.setNumber(distance, "Sampling", 200)
    threshold = gmsh.model.mesh.field.add("Threshold")
    gmsh.model.mesh.field.setNumber(threshold, "InField", distance)
    gmsh.model.mesh.field.setNumber(threshold, "SizeMin", size.rim_element_size_mm)
    gmsh.model.mesh.field.setNumber(threshold, "SizeMax", size.element_size_mm)
    gmsh.model.mesh.field.setNumber(threshold, "DistMin", 0.0)
    gmsh.model.mesh.field.setNumber(threshold, "DistMax", size.rim_grading_mm)
    gmsh.model.mesh.field.setAsBackgroundMesh(threshold)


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


def straighten_inverted(points: np.ndarray, tets: np.ndarray, rounds: int = 20) -> np.ndarray:
    """Move the edge nodes of elements with a non-positive Jacobian to their edge midpoints."""
    points = points.copy()
    for _ in range(rounds):
        bad = np.flatnonzero(jacobian_minimum(points, tets) <= 0)
        if bad.size == 0:
            return points
        for k, (i, j) in enumerate(EDGES):
            t = tets[bad]
            points[t[:, 4 + k]] = 0.5 * (points[t[:, i]] + points[t[:, j]])
    raise ConvergenceError(f"{bad.size} tetrahedra stay inverted after straightening their edges")
