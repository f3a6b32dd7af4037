"""Facet quadrature on strongly curved 10-node tetrahedra (cardiocal.fe.facets)."""

from __future__ import annotations

import numpy as np
import pytest
from skfem import Basis, ElementTetP2, MeshTet, MeshTet2

from cardiocal.fe.facets import facet_basis

#: the 10 nodes (mm; vertices, then mid-side nodes in skfem's local order) of element 44568 of the
#: paper-preset phantom mesh, beside rv_endo facet 88491: valid (detDF min/max 0.18) and strongly
#: curved; scikit-fem 12's FacetBasis does not invert its map on any of its four faces
CURVED_ELEMENT_MM = np.array(
    [
        [15.38801214319058, 27.63145975477046, -7.341397424736218],
        [14.33683896295523, 26.64567873370822, -8.28585306830286],
        [14.35259775047267, 26.76611479483438, -6.276494433257801],
        [13.78147180190998, 29.36652472036961, -6.833258615477875],
        [14.60222824316034, 27.25129884735328, -7.810187962873039],
        [14.36634163348291, 26.69652855285894, -7.281210127218682],
        [14.55157473333618, 27.28409317731804, -6.861192617855474],
        [14.58474197255028, 28.49899223757004, -7.087328020107046],
        [14.05915538243261, 28.00610172703892, -7.559555841890367],
        [14.06703477619133, 28.066319757602, -6.554876524367838],
    ]
).T


def one_element_mesh(nodes_mm: np.ndarray) -> MeshTet2:
    """A one-element MeshTet2 whose element has the given 10 nodes in local order."""
    local_to_global = Basis(
        MeshTet(nodes_mm[:, :4].copy(), np.arange(4).reshape(4, 1)), ElementTetP2()
    ).element_dofs[:, 0]
    doflocs = np.zeros((3, 10))
    doflocs[:, local_to_global] = nodes_mm
    return MeshTet2(doflocs=doflocs, t=np.arange(4).reshape(4, 1))


@pytest.mark.parametrize(
    "nodes_mm",
    [
        CURVED_ELEMENT_MM,
        CURVED_ELEMENT_MM[:, :4]
        @ np.c_[
            np.eye(4),
            0.5
            * np.array(
                [[1, 1, 0, 0], [0, 1, 1, 0], [1, 0, 1, 0], [1, 0, 0, 1], [0, 1, 0, 1], [0, 0, 1, 1]]
            ).T,
        ],
    ],
    ids=["curved", "straight"],
)
def test_divergence_theorem_on_a_curved_element(nodes_mm):
    """V = 1/3 oint x . n dA over the element's four curved faces equals the volume int detDF dX
    (both integrands polynomial: degree 4 on the faces, 6 in the cell, so exact at those orders),
    and the faces close: oint n dA = 0."""
    mesh = one_element_mesh(nodes_mm)
    basis = facet_basis(mesh, np.arange(4), intorder=4)
    x = np.asarray(basis.global_coordinates())
    flux_mm3 = np.sum(np.einsum("ifq,ifq->fq", x, np.asarray(basis.normals)) * basis.dx) / 3.0
    volume_mm3 = Basis(mesh, ElementTetP2(), intorder=6).dx.sum()
    assert flux_mm3 == pytest.approx(volume_mm3, rel=1e-12)
    closure = np.einsum("ifq,fq->i", np.asarray(basis.normals), basis.dx)
    assert np.abs(closure).max() < 1e-12 * np.sum(basis.dx)


def test_spring_matrix_integrates_on_the_curved_face(tube_mesh):
    """The elastic-support matrix is integrated on the curved P2 facets, not their chords: a
    uniform axial displacement of the tube's outer cylinder (r = 20 mm, 30 mm long) stores
    k |u|^2 A / 2 with A = 2 pi r L to 1e-5 (integrated on the 6 mm chords: 0.27 % short)."""
    from cardiocal.fe import Spring
    from cardiocal.fe.solver import _spring_matrix, boundary_facets

    k_kpa_per_mm = 2.0
    matrix = _spring_matrix(
        tube_mesh, boundary_facets(tube_mesh, "outer"), Spring("outer", k_kpa_per_mm)
    )
    axial = np.zeros(matrix.shape[0])
    axial[2::3] = 1.0
    area_mm2 = axial @ matrix @ axial / k_kpa_per_mm
    assert area_mm2 == pytest.approx(2 * np.pi * 20.0 * 30.0, rel=1e-5)
