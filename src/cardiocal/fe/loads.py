"""Follower pressure on a surface (a cavity pressure), assembled like the volume terms.

With ``n da = J F^-T N dA = cof(F) N dA`` (Nanson) and traction ``t = -p n`` (positive pressure
pushes against the solid's outward normal n, as a cavity pressure on the endocardium), the
residual and its derivative are (Holzapfel 2000, section 8.4, "live" pressure loads)

    R_u += int_S p cof(F) N . du dA
    K_uu += int_S p du_i d2J/dF_iJ dF_kL N_J Grad_L Du_k dA.

The load stiffness is symmetric after assembly only when the load is conservative (the loaded
surface closed, or its rim held by Dirichlet conditions); in general it is not. Its symmetric part
goes into the symmetric upper-triangle storage, its skew part into a separate sparse matrix; the
solver then switches to an unsymmetric factorisation, so Newton keeps its consistent tangent.
"""

from __future__ import annotations

import numpy as np

from cardiocal.fe.assembly import MixedSpace
from cardiocal.fe.boundary import Pressure, _evaluate
from cardiocal.fe.facets import facet_basis
from cardiocal.fe.kinematics import (
    EYE,
    determinant_and_inverse_transpose,
    jacobian_second_derivative,
)


class FollowerPressure:
    """Precomputed facet data of one :class:`~cardiocal.fe.boundary.Pressure` condition."""

    def __init__(self, space: MixedSpace, facets: np.ndarray, load: Pressure):
        self.load = load
        basis = facet_basis(space.mesh, facets)
        self.values = np.stack(
            [np.asarray(basis.basis[a][0]) for a in range(10)], axis=-1
        )  # (nf, nq, 10)
        self.grad = np.stack([basis.basis[a][0].grad for a in range(10)]).transpose(
            2, 3, 0, 1
        )  # (nf, nq, 10, 3)
        self.normal_area = (
            np.moveaxis(basis.normals, 0, -1) * basis.dx[..., None]
        )  # (nf, nq, 3): N dA
        self.nodes = basis.element_dofs.T.astype(np.int64)  # (nf, 10)
        self.dofs = (3 * self.nodes[:, :, None] + np.arange(3)).reshape(-1, 30)
        rows, cols = np.triu_indices(30)
        self._local = (rows, cols)
        self.positions = space.positions(self.dofs[:, rows].ravel(), self.dofs[:, cols].ravel())
        self.rows_full = np.repeat(self.dofs, 30, axis=1).ravel()
        self.cols_full = np.tile(self.dofs, (1, 30)).ravel()
        self.n_u = space.n_u
        self.nnz = space.nnz

    def add(
        self, u: np.ndarray, t: float, residual: np.ndarray, data: np.ndarray | None
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
        """Add the residual (and symmetric tangent part) at ``u`` and load ``t``.

        Returns the skew part of the tangent as COO ``(rows, cols, values)`` when ``data`` is given.
        """
        p = _evaluate(self.load.pressure_kpa, t)
        if p == 0.0:
            return None
        ue = u.reshape(-1, 3)[self.nodes]
        F = EYE + np.einsum("fai,fqaJ->fqiJ", ue, self.grad)
        J, H = determinant_and_inverse_transpose(F)
        cof_n = J[..., None] * np.einsum("fqiJ,fqJ->fqi", H, self.normal_area)
        r = p * np.einsum("fqi,fqa->fai", cof_n, self.values).reshape(-1, 30)
        residual[: self.n_u] += np.bincount(self.dofs.ravel(), r.ravel(), minlength=self.n_u)
        if data is None:
            return None
        T = np.einsum("fqiJkL,fqJ->fqikL", jacobian_second_derivative(J, H), self.normal_area)
        k = p * np.einsum("fqa,fqikL,fqbL->faibk", self.values, T, self.grad).reshape(-1, 30, 30)
        symmetric = 0.5 * (k + k.transpose(0, 2, 1))
        rows, cols = self._local
        data += np.bincount(self.positions, symmetric[:, rows, cols].ravel(), minlength=self.nnz)
        return self.rows_full, self.cols_full, (k - symmetric).ravel()
