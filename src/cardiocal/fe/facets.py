"""Facet quadrature on curved 10-node tetrahedra that does not lose strongly curved elements.

scikit-fem's :class:`~skfem.FacetBasis` maps each facet quadrature point back into its element's
reference coordinates with ``MappingIsoparametric.invF``: Newton's method started at
(0.5, 0.5, 0.5), outside the reference tetrahedron, with every coordinate clipped to [0, 1]. On a
strongly curved P2 element that iteration need not converge (e.g. element 44568 of the
``paper`` phantom mesh, next to ``rv_endo`` facet 88491, has a valid Jacobian, min/max 0.18 over
its quadrature points, yet fails from all four faces; some ``epi`` facets too). Started from the
inverse of the element's affine (vertex) map instead, which is exact for straight elements and
close for curved ones, and without clipping, the same Newton iteration converges.
"""

from __future__ import annotations

import numpy as np
from skfem import Element, ElementTetP2, FacetBasis, MeshTet2
from skfem.mapping import MappingAffine, MappingIsoparametric

from cardiocal.errors import ConvergenceError


class AffineStartedIsoparametric(MappingIsoparametric):
    """The mesh's isoparametric mapping with ``invF`` started from the affine inverse
    (module docstring)."""

    def __init__(self, mesh: MeshTet2):
        super().__init__(mesh, mesh.elem(), mesh.bndelem)
        self._affine = MappingAffine(mesh)

    def invF(self, x, tind=None, newton_max_iters=50, newton_tol=1e-12):
        X = self._affine.invF(x, tind=tind)
        for _ in range(newton_max_iters):
            dX = np.einsum("ijkl,jkl->ikl", self.invDF(X, tind), x - self.F(X, tind))
            X = X + dX
            if (np.linalg.norm(dX, 1, (0, 2)) < newton_tol).all():
                return X
        raise ConvergenceError(
            "inverse isoparametric map: Newton did not reach "
            f"{newton_tol:g} in {newton_max_iters} iterations"
        )


def facet_basis(
    mesh: MeshTet2, facets: np.ndarray, element: Element | None = None, intorder: int = 4
) -> FacetBasis:
    """:class:`~skfem.FacetBasis` of ``element`` (default scalar P2) on ``facets`` with
    :class:`AffineStartedIsoparametric`."""
    element = ElementTetP2() if element is None else element
    return FacetBasis(
        mesh, element, facets=facets, intorder=intorder, mapping=AffineStartedIsoparametric(mesh)
    )
