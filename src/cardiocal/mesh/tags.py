"""Boundary tags of a 10-node tetrahedral mesh, found from the geometry, and the cavity caps.

Node ordering (meshio ``tetra10`` = VTK quadratic tetrahedron): corners 0-3, then the nodes of
edges (0,1), (1,2), (0,2), (0,3), (1,3), (2,3). Boundary facets are ``triangle6``: corners a, b, c
(counter-clockwise seen from outside the solid, i.e. the right-hand normal points out of the
solid), then the nodes of edges (a,b), (b,c), (c,a).

Tags: ``base`` = facets with every corner on the base plane z = z_base; ``apex`` = on the apex
plane; the rest of the boundary falls into three edge-connected components: ``epi`` (the one that
meets the apex facets), ``lv_endo`` (the other component nearer the long axis, which is the LV's)
and ``rv_endo``. Each cavity's cap is the region of the base plane inside the free boundary loop
of its endocardium: the loop is returned ordered (corner, edge node, corner, ...) and oriented
counter-clockwise seen from +z, so the cap's normal is +z, out of the cavity.
"""

from __future__ import annotations

import numpy as np
from scipy import sparse

from cardiocal.errors import InputError

TAGS = ("base", "apex", "lv_endo", "rv_endo", "epi")
#: (corners, edge nodes (a,b), (b,c), (c,a)) of the four faces of a tetra10, and the opposite corner
_FACES = (
    ((0, 1, 2), (4, 5, 6), 3),
    ((0, 1, 3), (4, 8, 7), 2),
    ((1, 2, 3), (5, 9, 8), 0),
    ((0, 2, 3), (6, 9, 7), 1),
)


def boundary_facets(points: np.ndarray, tetra10: np.ndarray) -> np.ndarray:
    """Boundary ``triangle6`` facets of the mesh, oriented with the normal out of the solid."""
    face_parts: list[np.ndarray] = []
    opposite_parts: list[np.ndarray] = []
    for corners, mids, opp in _FACES:
        face_parts.append(tetra10[:, list(corners) + list(mids)])
        opposite_parts.append(tetra10[:, opp])
    faces = np.concatenate(face_parts)
    opposite = np.concatenate(opposite_parts)
    key = np.sort(faces[:, :3], axis=1)
    _, inverse, counts = np.unique(key, axis=0, return_inverse=True, return_counts=True)
    once = counts[inverse.ravel()] == 1
    faces, opposite = faces[once], opposite[once]
    a, b, c = (points[faces[:, i]] for i in range(3))
    normal = np.cross(b - a, c - a)
    inward = np.einsum("ij,ij->i", normal, points[opposite] - a) > 0
    flipped = faces[:, [0, 2, 1, 5, 4, 3]]  # (a, c, b) with edges (a,c), (c,b), (b,a)
    faces[inward] = flipped[inward]
    return faces


def _edge_components(faces: np.ndarray) -> np.ndarray:
    """Label of the edge-connected component of each facet."""
    n = len(faces)
    edges = np.concatenate([np.sort(faces[:, [i, (i + 1) % 3]], axis=1) for i in range(3)])
    owner = np.tile(np.arange(n), 3)
    _, edge_id = np.unique(edges, axis=0, return_inverse=True)
    edge_id = edge_id.ravel()
    incidence = sparse.csr_matrix((np.ones(len(owner)), (owner, edge_id)))
    adjacency = incidence @ incidence.T
    _, labels = sparse.csgraph.connected_components(adjacency, directed=False)
    return labels


def classify(
    points: np.ndarray,
    tetra10: np.ndarray,
    base_z_mm: float,
    apex_z_mm: float,
    source: str = "mesh",
) -> dict[str, np.ndarray]:
    """Tag -> oriented ``triangle6`` facets (see module docstring)."""
    faces = boundary_facets(points, tetra10)
    z = points[faces[:, :3], 2]
    tol = 1e-6 * max(1.0, float(np.ptp(points)))
    on_base = np.all(np.abs(z - base_z_mm) < tol, axis=1)
    on_apex = np.all(np.abs(z - apex_z_mm) < tol, axis=1)
    if not on_base.any() or not on_apex.any():
        raise InputError(
            source,
            "base/apex",
            "no boundary facet on the "
            f"plane z = {base_z_mm if not on_base.any() else apex_z_mm} mm",
        )
    rest = faces[~on_base & ~on_apex]
    labels = _edge_components(rest)
    count = labels.max() + 1
    if count != 3:
        raise InputError(
            source,
            "surfaces",
            f"{count} wall surfaces between the base and apex planes, "
            "expected 3 (epicardium, LV and RV endocardium)",
        )
    apex_nodes = np.unique(faces[on_apex][:, :3])
    touches_apex = [np.isin(rest[labels == k][:, :3], apex_nodes).any() for k in range(3)]
    if sum(touches_apex) != 1:
        raise InputError(
            source,
            "surfaces",
            "expected exactly one wall surface (the epicardium) to meet the apex plane",
        )
    epi = int(np.argmax(touches_apex))
    endo = [k for k in range(3) if k != epi]
    radius = [
        np.linalg.norm(points[np.unique(rest[labels == k][:, :3])][:, :2].mean(axis=0))
        for k in endo
    ]
    lv, rv = (endo[0], endo[1]) if radius[0] < radius[1] else (endo[1], endo[0])
    return {
        "base": faces[on_base],
        "apex": faces[on_apex],
        "lv_endo": rest[labels == lv],
        "rv_endo": rest[labels == rv],
        "epi": rest[labels == epi],
    }


def cap_loop(
    points: np.ndarray, endo: np.ndarray, source: str = "mesh", name: str = "endo"
) -> np.ndarray:
    """Ordered free-boundary loop (corner, edge node, corner, ...) of an endocardial surface,
    counter-clockwise seen from +z (cap normal +z, out of the cavity)."""
    directed = {}
    for i in range(3):
        a, b, m = endo[:, i], endo[:, (i + 1) % 3], endo[:, 3 + i]
        for u, v, w in zip(a.tolist(), b.tolist(), m.tolist(), strict=True):
            directed[(u, v)] = w
    free = {(u, v): w for (u, v), w in directed.items() if (v, u) not in directed}
    if not free:
        raise InputError(source, name, "endocardium has no opening at the base")
    following = {}
    for u, v in free:
        if u in following:
            raise InputError(source, name, "endocardial opening is not a single simple loop")
        following[u] = v
    start = next(iter(following))
    loop: list[int] | np.ndarray
    loop, node = [], start
    for _ in range(len(following)):
        nxt = following[node]
        loop += [node, free[(node, nxt)]]
        node = nxt
        if node == start:
            break
    if node != start or len(loop) != 2 * len(following):
        raise InputError(source, name, "endocardial opening is not a single simple loop")
    loop = np.array(loop)
    xy = points[loop, :2]
    signed_area = 0.5 * np.sum(xy[:, 0] * np.roll(xy[:, 1], -1) - np.roll(xy[:, 0], -1) * xy[:, 1])
    if signed_area < 0:
        loop = np.roll(loop[::-1], 1)
    return loop
