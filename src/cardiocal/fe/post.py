"""Post-processing of a :class:`~cardiocal.fe.solver.Solution`: reactions, point values, strain and
stress, cylindrical components, paths, cavity volume, HDF5 results and XDMF time series.
Units: mm, kPa, mN.

Stress: ``P = P_W(F) - p J F^-T`` (first Piola-Kirchhoff) and Cauchy ``sigma = P F^T / J``;
strain: Green-Lagrange ``E = (F^T F - I)/2``. Point values are taken at *reference* positions
(material points such as markers), inside the undeformed mesh. ``P_W`` is the law's stress at the
step's load parameter (an active tension's time); a fibre field is taken at the evaluation points
(:meth:`~cardiocal.fe.fibres.FibreField.sample`: its rule there, or else the frame of the nearest
quadrature point of the element).
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import meshio
import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree
from skfem import CellBasis, ElementTetP1, ElementTetP2

from cardiocal.errors import InputError
from cardiocal.fe.cardiac_laws import with_fibres
from cardiocal.fe.facets import facet_basis
from cardiocal.fe.kinematics import EYE, determinant_and_inverse_transpose, green_lagrange
from cardiocal.fe.materials import stress_and_tangent
from cardiocal.fe.solver import Solution, boundary_facets
from cardiocal.io import Meta, atomic_hdf5, put_dataset


def reaction(
    solution: Solution,
    boundary: str,
    step: int = -1,
    moment_point_mm: Sequence[float] = (0.0, 0.0, 0.0),
) -> tuple[np.ndarray, np.ndarray]:
    """Resultant force (mN) and moment (mN mm, about ``moment_point_mm``) the body exerts on
    a Dirichlet face.

    Sum of the converged nodal residual forces ``f_a`` (internal minus external) over the face's P2
    nodes and of ``(x_a - x_0) x f_a`` with ``x_a`` the deformed node positions: the variationally
    consistent reaction, i.e. the virtual work of the residual on a unit translation / rigid
    rotation of the face.
    """
    space = solution.space
    nodes = space.ubasis.get_dofs(boundary_facets(space.mesh, boundary)).all()
    force = solution.reaction_mn[step][nodes]
    x = space.nodes_mm[:, nodes].T + solution.displacement_mm[step][nodes]
    moment = np.cross(x - np.asarray(moment_point_mm, dtype=float), force).sum(axis=0)
    return force.sum(axis=0), moment


@dataclass(frozen=True)
class PointValues:
    """Fields at material points (n points)."""

    displacement_mm: np.ndarray  # (n, 3)
    pressure_kpa: np.ndarray  # (n,) the mixed formulation's pressure field
    deformation_gradient: np.ndarray  # (n, 3, 3)
    green_lagrange: np.ndarray  # (n, 3, 3)
    cauchy_kpa: np.ndarray  # (n, 3, 3)


def _stresses(
    solution: Solution,
    F: np.ndarray,
    p: np.ndarray,
    points_mm: np.ndarray,
    cells: np.ndarray,
    step: int,
) -> np.ndarray:
    """Cauchy stress (n, 3, 3) at reference points (3, n) in elements ``cells`` from F
    (n, 3, 3) and p (n,)."""
    ubasis = solution.space.ubasis
    law = with_fibres(
        solution.material,
        lambda field: field.sample(points_mm, cells, np.asarray(ubasis.global_coordinates())),
    )
    J, H = determinant_and_inverse_transpose(F)
    isochoric = solution.bulk_modulus_kpa is not None
    P, _ = stress_and_tangent(
        law, F[:, None], isochoric, tangent=False, load=float(solution.times[step])
    )
    P = P[:, 0] - (p * J)[..., None, None] * H
    return np.einsum("...iJ,...kJ->...ik", P, F) / J[..., None, None]


def evaluate(
    solution: Solution,
    points_mm: np.ndarray,
    step: int = -1,
    location: tuple[np.ndarray, np.ndarray] | None = None,
) -> PointValues:
    """Displacement, pressure, F, E and Cauchy stress at reference points ``points_mm`` (3, n).

    ``location``: the points' elements and reference coordinates from :func:`locate`, when the
    same points are evaluated at many steps (located once instead of at every call).
    """
    space = solution.space
    points = np.asarray(points_mm, dtype=float)
    if points.ndim != 2 or points.shape[0] != 3:
        raise InputError(None, "points_mm", f"must have shape (3, n), got {points.shape}")
    mapping = space.ubasis.mapping
    cells, local = locate(solution, points) if location is None else location
    u, grad_u = interpolate_p2(space, solution.displacement_mm[step], (cells, local))
    assert grad_u is not None
    pressure = np.zeros(points.shape[1])
    vertices = space.pbasis.element_dofs.T[cells]
    linear = ElementTetP1()
    for m in range(4):
        phi = linear.gbasis(mapping, local, m, tind=cells)[0]
        pressure += np.asarray(phi)[:, 0] * solution.pressure_kpa[step][vertices[:, m]]
    F = EYE + grad_u
    return PointValues(
        u, pressure, F, green_lagrange(F), _stresses(solution, F, pressure, points, cells, step)
    )


def interpolate_p2(
    space, nodal: np.ndarray, location: tuple[np.ndarray, np.ndarray], gradient: bool = True
) -> tuple[np.ndarray, np.ndarray | None]:
    """P2 fields given at the nodes (..., n_nodes, 3) and their reference gradients at located
    points (``location`` from :func:`locate`): values (..., n, 3) and d/dX (..., n, 3, 3) (None
    without ``gradient``). The basis functions are evaluated once for every leading index."""
    cells, local = location
    nodes = space.element_nodes[cells]  # (n, 10)
    values = np.zeros(nodal.shape[:-2] + (cells.size, 3))
    grad = np.zeros(nodal.shape[:-2] + (cells.size, 3, 3)) if gradient else None
    element = ElementTetP2()
    for a in range(10):
        phi = element.gbasis(space.ubasis.mapping, local, a, tind=cells)[0]
        at_nodes = nodal[..., nodes[:, a], :]
        values += np.asarray(phi)[:, 0, None] * at_nodes
        if gradient:
            grad += at_nodes[..., :, None] * phi.grad[:, :, 0].T[:, None, :]
    return values, grad


def point_sensitivities(
    solution: Solution,
    displacement_sensitivity_mm: np.ndarray,
    points_mm: np.ndarray,
    location: tuple[np.ndarray, np.ndarray] | None = None,
) -> np.ndarray:
    """du/dtheta (n_steps, n_parameters, n, 3) at reference points (3, n) from the nodal
    sensitivities (n_steps, n_parameters, n_nodes, 3) of :func:`cardiocal.fe.sensitivities` (or,
    with one parameter, (n_steps, n_nodes, 3) of :func:`cardiocal.fe.flexibility_sensitivity`):
    the displacement's interpolation is linear in its nodal values, so it carries the derivative."""
    field = np.asarray(displacement_sensitivity_mm, dtype=float)
    field = field[:, None] if field.ndim == 3 else field
    location = (
        locate(solution, np.asarray(points_mm, dtype=float)) if location is None else location
    )
    return interpolate_p2(solution.space, field, location, gradient=False)[0]


def find_elements(
    solution: Solution, points_mm: np.ndarray, candidates: int = 16
) -> tuple[np.ndarray, np.ndarray]:
    """Element (-1 for a point in none) and reference-element coordinates (3, n, 1) of reference
    points (3, n).

    Each point tries first the ``candidates`` elements with the nearest centroids, then, if none
    holds it, every element whose centroid is within the largest centroid-to-node distance of any
    element and whose bounding box (its nodes' range, padded by a millionth of the mesh size)
    contains it: an element's centroid can be farther from a point inside it than many others' (a
    sliver), so the nearest centroids alone miss points well inside the mesh. Each trial
    is a fixed number of Newton steps on the isoparametric map (no exception for far elements,
    unlike skfem's finder).
    """
    space = solution.space
    nodes = space.nodes_mm[:, space.element_nodes]  # (3, n_elements, 10)
    size = float(np.ptp(space.mesh.p, axis=1).max())
    k = min(candidates, space.n_elements)
    _, nearest = cKDTree(nodes.mean(axis=2).T).query(points_mm.T, k)
    nearest = nearest.reshape(points_mm.shape[1], k)
    cells = np.full(points_mm.shape[1], -1)
    local = np.zeros(points_mm.shape + (1,))
    for j in range(k):
        todo = np.flatnonzero(cells < 0)
        if todo.size == 0:
            break
        _try_elements(space, points_mm, todo, nearest[todo, j], size, cells, local)
    todo = np.flatnonzero(cells < 0)
    if todo.size:
        centroids = nodes.mean(axis=2)
        reach = float(np.linalg.norm(nodes - centroids[:, :, None], axis=0).max())
        pad = 1e-6 * size
        low, high = nodes.min(axis=2) - pad, nodes.max(axis=2) + pad  # (3, n_elements)
        near = cKDTree(centroids.T).query_ball_point(points_mm[:, todo].T, reach)
        point = np.repeat(np.arange(todo.size), [len(n) for n in near])
        element = np.fromiter((e for n in near for e in n), dtype=np.int64, count=point.size)
        at = points_mm[:, todo[point]]
        boxed = np.all((at >= low[:, element]) & (at <= high[:, element]), axis=0)
        point, element = point[boxed], element[boxed]
        rank = np.arange(point.size) - np.searchsorted(point, point)  # order within each point
        for r in range(int(rank.max()) + 1 if rank.size else 0):
            pick = (rank == r) & (cells[todo[point]] < 0)
            if pick.any():
                _try_elements(
                    space, points_mm, todo[point[pick]], element[pick], size, cells, local
                )
    return cells, local


def _try_elements(space, points_mm, which, tind, size, cells, local) -> None:
    """Newton on the isoparametric maps of elements ``tind`` for the points ``which``; a point
    that one of them holds gets its element and reference coordinates in ``cells``, ``local``."""
    mapping = space.ubasis.mapping
    target = points_mm[:, which, None]
    X = np.full(target.shape, 0.25)
    for _ in range(25):
        X = np.clip(
            X + np.einsum("ijkl,jkl->ikl", mapping.invDF(X, tind), target - mapping.F(X, tind)),
            -0.1,
            1.1,
        )
    error = np.linalg.norm(mapping.F(X, tind) - target, axis=0)[:, 0]
    bary = np.vstack([X[:, :, 0], 1.0 - X[:, :, 0].sum(axis=0)])
    found = (error < 1e-9 * size) & np.all(bary >= -1e-9, axis=0)
    cells[which[found]] = tind[found]
    local[:, which[found]] = np.clip(X[:, found], 0.0, 1.0)


def locate(
    solution: Solution, points_mm: np.ndarray, candidates: int = 16
) -> tuple[np.ndarray, np.ndarray]:
    """:func:`find_elements` for points that must all lie in the mesh: a point in no element is
    refused, naming it."""
    cells, local = find_elements(solution, points_mm, candidates)
    if np.any(cells < 0):
        first = np.flatnonzero(cells < 0)[0]
        raise InputError(
            None,
            "points_mm",
            f"point {first} "
            f"{points_mm[:, first].round(4).tolist()} mm lies outside the reference mesh",
        )
    return cells, local


def element_fields(solution: Solution, step: int = -1) -> dict[str, np.ndarray]:
    """Green-Lagrange strain and Cauchy stress (kPa) at each element's centroid,
    (n_elements, 3, 3)."""
    space = solution.space
    centroid = (np.full((3, 1), 0.25), np.array([1.0 / 6.0]))
    ubasis = CellBasis(space.mesh, ElementTetP2(), quadrature=centroid)
    pbasis = CellBasis(space.mesh, ElementTetP1(), quadrature=centroid)
    u_nodes = solution.displacement_mm[step]
    grad_u = np.zeros((space.n_elements, 3, 3))
    for a in range(10):
        grad_u += (
            u_nodes[space.element_nodes[:, a]][:, :, None]
            * ubasis.basis[a][0].grad[:, :, 0].T[:, None, :]
        )
    p = sum(
        np.asarray(pbasis.basis[m][0])[:, 0] * solution.pressure_kpa[step][pbasis.element_dofs[m]]
        for m in range(4)
    )
    F = EYE + grad_u
    cells = np.arange(space.n_elements)
    centroids = np.asarray(ubasis.global_coordinates())[:, :, 0]
    return {
        "green_lagrange": green_lagrange(F),
        "cauchy_kpa": _stresses(solution, F, p, centroids, cells, step),
    }


def node_basis(mesh) -> CellBasis:
    """The P2 basis of ``mesh`` evaluated at each element's 10 nodes and its centroid (the points of
    :func:`node_jacobians`; the weights are unused)."""
    element = ElementTetP2()
    points = np.hstack([element.doflocs.T, np.full((3, 1), 0.25)])
    return CellBasis(mesh, element, quadrature=(points, np.full(points.shape[1], 1.0 / 66.0)))


def node_jacobians(mesh, displacement_mm: np.ndarray, basis: CellBasis | None = None) -> np.ndarray:
    """J = det F (n_elements, 11) of the displacement ``displacement_mm`` (n_nodes, 3; P2 nodes in
    ``mesh.doflocs`` order) at each element's 10 nodes and its centroid (``basis``: the mesh's
    :func:`node_basis`, built here when not given).

    The solver's admissibility check sees J only at its quadrature points (4 an element at the
    default order); an element can fold between them, its map turning inside out at a corner
    while J stays positive at every quadrature point. A J <= 0 here is such a fold: the discrete
    state there is not a deformation, which needs J > 0 at every material point."""
    basis = basis or node_basis(mesh)
    grad_u = np.stack(
        [basis.interpolate(np.ascontiguousarray(displacement_mm[:, i])).grad for i in range(3)]
    )  # (3, 3, ne, 11)
    return np.linalg.det(np.moveaxis(grad_u, (0, 1), (-2, -1)) + EYE)


@dataclass(frozen=True)
class FoldedElements:
    """The smallest node Jacobian of each step (:func:`node_jacobians`) and where it is."""

    min_jacobian: np.ndarray  # (n_steps,)
    element: np.ndarray  # (n_steps,) the element of the step's smallest J
    centroid_mm: np.ndarray  # (n_steps, 3) its reference centroid

    @property
    def folded_steps(self) -> np.ndarray:
        """Indices of the steps with an element folded (J <= 0 at a node or the centroid)."""
        return np.flatnonzero(self.min_jacobian <= 0.0)


def folded_elements(solution: Solution) -> FoldedElements:
    """:class:`FoldedElements` of every step of ``solution`` (the node basis built once)."""
    mesh = solution.space.mesh
    basis = node_basis(mesh)
    elements: list[int] | np.ndarray
    minima, elements = [], []
    for step in range(solution.times.size):
        J = node_jacobians(mesh, solution.displacement_mm[step], basis)
        e = int(np.argmin(J.min(axis=1)))
        minima.append(float(J[e].min()))
        elements.append(e)
    elements = np.array(elements, dtype=np.int64)
    return FoldedElements(np.array(minima), elements, mesh.p[:, mesh.t[:, elements]].mean(axis=1).T)


def cylindrical_components(
    tensors: np.ndarray,
    points_mm: np.ndarray,
    axis_point_mm: Sequence[float],
    axis_direction: Sequence[float],
) -> np.ndarray:
    """Components ``T_ab`` (a, b in r, theta, z) of Cartesian tensors (..., n, 3, 3)
    at points (3, n).

    ``e_z`` is the unit axis direction, ``e_r`` the unit radial direction from the axis to the
    point, ``e_theta = e_z x e_r``; ``T_cyl = Q T Q^T`` with the rows of Q the basis vectors. Use
    reference positions for material tensors (E) and deformed positions for spatial ones (sigma).
    """
    ez = np.asarray(axis_direction, dtype=float)
    ez = ez / np.linalg.norm(ez)
    d = np.asarray(points_mm, dtype=float).T - np.asarray(axis_point_mm, dtype=float)
    radial = d - np.outer(d @ ez, ez)
    length = np.linalg.norm(radial, axis=1)
    if np.any(length <= 1e-12 * max(1.0, float(np.abs(d).max()))):
        raise InputError(
            None, "points_mm", "a point lies on the axis, where the radial direction is undefined"
        )
    er = radial / length[:, None]
    et = np.cross(ez, er)
    Q = np.stack([er, et, np.broadcast_to(ez, er.shape)], axis=1)  # (n, 3, 3) rows e_r, e_t, e_z
    return np.einsum("nai,...nij,nbj->...nab", Q, tensors, Q)


def line_points(start_mm: Sequence[float], end_mm: Sequence[float], n: int) -> np.ndarray:
    """``n`` equally spaced points (3, n) on the straight path from ``start_mm`` to ``end_mm``."""
    if n < 2:
        raise InputError(None, "n", f"a path needs at least 2 points, got {n}")
    s = np.linspace(0.0, 1.0, n)
    return (
        np.asarray(start_mm, float)[:, None]
        + s * (np.asarray(end_mm, float) - np.asarray(start_mm, float))[:, None]
    )


def cavity_volume(solution: Solution, boundary: str, step: int | None = -1) -> float:
    """Volume (mm^3) of the cavity bounded by the surface ``boundary`` and cone caps over its rims.

    Divergence theorem on the closed surface S + caps:
    ``V = -1/3 [int_S x . n da + sum_k c_k . A_k]`` with n the solid's outward normal (it points
    into the cavity, hence the sign), ``n da = J F^-T N dA`` on the deformed surface, and each rim
    loop k of S closed by the cone from the rim's centroid ``c_k``: on a cone with apex c,
    ``(x - c) . n = 0``, so the cap adds ``c_k . A_k`` with its vector area
    ``A_k = -1/2 oint_k x x dx`` (rim oriented by S, curved P2 edges integrated exactly). A planar
    rim gives the flat cap. ``step=None`` gives the reference configuration.
    """
    return float(cavity_volumes(solution, boundary, [step])[0])


def cavity_volumes(solution: Solution, boundary: str, steps: Sequence[int | None]) -> np.ndarray:
    """:func:`cavity_volume` (mm^3) at each of ``steps``, the facet quadrature built once."""
    space = solution.space
    facets = boundary_facets(space.mesh, boundary)
    basis = facet_basis(space.mesh, facets)
    reference = np.zeros((space.n_nodes, 3))
    return np.array(
        [
            _enclosed_volume(
                solution,
                facets,
                basis,
                reference if step is None else solution.displacement_mm[step],
            )
            for step in steps
        ]
    )


def _enclosed_volume(solution: Solution, facets: np.ndarray, basis, u_nodes: np.ndarray) -> float:
    """The divergence-theorem volume of :func:`cavity_volume` for nodal
    displacements ``u_nodes``."""
    u_q = np.zeros((3,) + basis.dx.shape)
    grad_u = np.zeros(basis.dx.shape + (3, 3))
    for a in range(10):
        ua = u_nodes[basis.element_dofs[a]]  # (nf, 3)
        u_q += ua.T[:, :, None] * np.asarray(basis.basis[a][0])[None]
        grad_u += ua[:, None, :, None] * np.moveaxis(basis.basis[a][0].grad, 0, -1)[:, :, None, :]
    F = EYE + grad_u
    J, H = determinant_and_inverse_transpose(F)
    normal_area = J[..., None] * np.einsum("fqiJ,Jfq->fqi", H, basis.normals)
    x = np.moveaxis(np.asarray(basis.global_coordinates()) + u_q, 0, -1)
    surface = float(np.sum(np.einsum("fqi,fqi->fq", x, normal_area) * basis.dx))
    caps = sum(
        float(c @ a) for c, a in _rim_caps(solution, facets, basis.normals[:, :, 0].T, u_nodes)
    )
    return -(surface + caps) / 3.0


def _rim_caps(solution: Solution, facets: np.ndarray, normals: np.ndarray, u_nodes: np.ndarray):
    """For each rim loop of the facet set: (centroid c_k, cap vector area A_k), deformed."""
    space = solution.space
    mesh = space.mesh
    tri = mesh.facets[:, facets].T.copy()  # (nf, 3)
    p = mesh.p[:, :].T
    flip = (
        np.einsum(
            "fi,fi->f", np.cross(p[tri[:, 1]] - p[tri[:, 0]], p[tri[:, 2]] - p[tri[:, 0]]), normals
        )
        < 0
    )
    tri[flip] = tri[flip][:, [0, 2, 1]]
    directed = np.vstack([tri[:, [0, 1]], tri[:, [1, 2]], tri[:, [2, 0]]])
    nv = np.int64(mesh.nvertices)
    keys = directed[:, 0] * nv + directed[:, 1]
    reverse = directed[:, 1] * nv + directed[:, 0]
    rim = directed[~np.isin(keys, reverse)]
    if rim.size == 0:
        return []
    edges = np.sort(mesh.edges, axis=0).astype(np.int64)
    edge_keys = edges[0] * nv + edges[1]
    order = np.argsort(edge_keys)
    rim_sorted = np.sort(rim, axis=1)
    index = order[
        np.searchsorted(edge_keys, rim_sorted[:, 0] * nv + rim_sorted[:, 1], sorter=order)
    ]
    mid = mesh.nvertices + index  # P2 node of each rim edge
    x = space.nodes_mm.T + u_nodes
    n_loops, label = connected_components(
        sp.coo_matrix(
            (np.ones(len(rim)), (rim[:, 0], rim[:, 1])), shape=(mesh.nvertices, mesh.nvertices)
        ),
        directed=False,
    )
    # oint x x dx over each quadratic edge x(s) = x0 (1-s)(1-2s) + 4 xm s(1-s) + x1 s(2s-1),
    # Gauss 2-point (exact)
    g = 0.5 + np.array([-0.5, 0.5]) / np.sqrt(3.0)
    x0, xm, x1 = x[rim[:, 0]], x[mid], x[rim[:, 1]]
    twice_area = np.zeros((len(rim), 3))
    for s in g:
        pos = x0 * ((1 - s) * (1 - 2 * s)) + xm * (4 * s * (1 - s)) + x1 * (s * (2 * s - 1))
        tangent = x0 * (4 * s - 3) + xm * (4 - 8 * s) + x1 * (4 * s - 1)
        twice_area += 0.5 * np.cross(pos, tangent)
    loops = []
    edge_loop = label[rim[:, 0]]
    for k in np.unique(edge_loop):
        members = edge_loop == k
        loop_nodes = np.unique(np.concatenate([rim[members].ravel(), mid[members]]))
        loops.append((x[loop_nodes].mean(axis=0), -0.5 * twice_area[members].sum(axis=0)))
    return loops


def write_hdf5(path: str | Path, solution: Solution, meta: Meta | None = None) -> Path:
    """The solution as an HDF5 result (atomic, with ``/meta``): mesh, load steps, fields, reactions.

    Datasets: ``/mesh/nodes_mm`` (n_nodes, 3), ``/mesh/tetra10`` (n_elements, 10; VTK/meshio node
    order), ``/load_steps`` (n_steps), ``/displacement_mm`` (n_steps, n_nodes, 3), ``/pressure_kpa``
    (n_steps, n_vertices; the mixed formulation's pressure at the vertex nodes 0..n_vertices-1) and
    ``/reaction_mn`` (n_steps, n_nodes, 3; support reactions at Dirichlet nodes).
    """
    space = solution.space
    with atomic_hdf5(path, meta) as handle:
        mesh = handle.create_group("mesh")
        put_dataset(mesh, "nodes_mm", space.nodes_mm.T, "mm", "reference positions of the P2 nodes")
        put_dataset(
            mesh, "tetra10", space.element_nodes, "1", "10-node tetrahedra (VTK node order)"
        )
        put_dataset(
            handle,
            "load_steps",
            solution.times,
            "1",
            "load parameter of each step (time in s for a time course)",
        )
        put_dataset(handle, "displacement_mm", solution.displacement_mm, "mm")
        put_dataset(
            handle,
            "pressure_kpa",
            solution.pressure_kpa,
            "kPa",
            "pressure field (Lagrange multiplier) at the vertices",
        )
        put_dataset(
            handle,
            "reaction_mn",
            solution.reaction_mn,
            "mN",
            "nodal residual: support reactions at Dirichlet nodes",
        )
    return Path(path)


def write_xdmf(path: str | Path, solution: Solution) -> Path:
    """XDMF + HDF5 time series (ParaView) of displacement, pressure, strain and stress on
    the 10-node mesh.

    Point data: ``displacement_mm``, ``pressure_kpa`` (P1, mid-side nodes get the edge average);
    cell data at element centroids: ``green_lagrange``, ``cauchy_kpa`` (9 components, row-major).
    The pair of files is written in a temporary folder and moved into place, the ``.xdmf`` last.
    """
    space = solution.space
    final = Path(path).with_suffix(".xdmf")
    final.parent.mkdir(parents=True, exist_ok=True)
    edges = space.mesh.edges
    with tempfile.TemporaryDirectory(dir=final.parent) as tmp:
        tmp_path = Path(tmp) / final.name
        # meshio's writer puts the .h5 beside the working directory, so write from inside the folder
        with contextlib.chdir(tmp), meshio.xdmf.TimeSeriesWriter(final.name) as writer:
            writer.write_points_cells(space.nodes_mm.T, [("tetra10", space.element_nodes)])
            for step, t in enumerate(solution.times):
                p_vertices = solution.pressure_kpa[step]
                p_nodes = np.concatenate(
                    [p_vertices, 0.5 * (p_vertices[edges[0]] + p_vertices[edges[1]])]
                )
                fields = element_fields(solution, step)
                writer.write_data(
                    float(t),
                    point_data={
                        "displacement_mm": solution.displacement_mm[step],
                        "pressure_kpa": p_nodes,
                    },
                    cell_data={name: [value.reshape(-1, 9)] for name, value in fields.items()},
                )
        h5 = tmp_path.with_suffix(".h5")
        os.replace(h5, final.with_suffix(".h5"))
        os.replace(tmp_path, final)
    return final
