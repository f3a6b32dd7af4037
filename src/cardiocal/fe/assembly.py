"""Mixed Taylor-Hood P2/P1 discretisation and the vectorised residual/tangent assembly.

Unknowns: displacement ``u`` (P2, isoparametric on the curved 10-node mesh, global index
``3 * node + component``) followed by the pressure ``p`` (P1 on the vertices). With the law's
stress ``P_W(F)``, the mixed functional (Zhu et al. 2014, section 4; Holzapfel 2000, section 8.4)

    Pi(u, p) = int_B0 [ W(F) - p (J - 1) - p^2 / (2 kappa) ] dV

gives the residuals and the symmetric (indefinite) consistent tangent

    R_u = int (P_W - p J H) : Grad du dV
    R_p = -int dp (J - 1 + p / kappa) dV
    K_uu = int Grad du : (A_W - p d2J/dFdF) : Grad Du dV
    K_up = -int Grad du : J H  Dp dV,    K_pp = -int dp Dp / kappa dV

with ``kappa = inf`` (no ``K_pp``) for exact incompressibility. Shape-function gradients on the
reference configuration, quadrature weights and the sparsity pattern (upper triangle in CSR,
explicit diagonal entries, as PARDISO's symmetric-indefinite mode needs) are computed once;
each iteration evaluates ``F = I + Grad u`` and a few batched products per element chunk, then
sums element entries into the CSR data with one ``bincount`` through a precomputed map.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from skfem import CellBasis, ElementTetP1, ElementTetP2, MeshTet2

from cardiocal.errors import InputError
from cardiocal.fe.kinematics import EYE, determinant_and_inverse_transpose
from cardiocal.fe.materials import Material, stress_and_tangent


class InadmissibleState(Exception):
    """A trial state with ``J <= 0`` or a non-finite stress at some quadrature point; ``element``
    is the first element with J <= 0 (None for a non-finite stress)."""

    def __init__(self, message: str, element: int | None = None):
        super().__init__(message)
        self.element = element


class MixedSpace:
    """Precomputed P2/P1 data on a MeshTet2: gradients, weights, dof maps and the CSR pattern.

    Parameters
    ----------
    mesh: 10-node tetrahedral mesh (coordinates in mm).
    intorder: quadrature order (2: 4 points a tetrahedron, 4: 11 points).
    chunk_elements: elements evaluated together (bounds the temporary memory).
    source: file the mesh came from, named in error messages.
    """

    def __init__(
        self,
        mesh: MeshTet2,
        intorder: int = 4,
        chunk_elements: int = 2000,
        source: str | None = None,
    ):
        if not isinstance(mesh, MeshTet2):
            raise InputError(
                source,
                "mesh",
                f"expected a 10-node tetrahedral skfem.MeshTet2, got {type(mesh).__name__}",
            )
        self.mesh = mesh
        self.source = source
        self.chunk_elements = int(chunk_elements)
        _check_element_validity(mesh, source)
        self.ubasis = CellBasis(mesh, ElementTetP2(), intorder=intorder)
        self.pbasis = CellBasis(mesh, ElementTetP1(), quadrature=(self.ubasis.X, self.ubasis.W))
        self.n_nodes = self.ubasis.N
        self.n_u = 3 * self.n_nodes
        self.n_p = self.pbasis.N
        self.n = self.n_u + self.n_p
        self.nodes_mm = self.ubasis.doflocs  # (3, n_nodes): reference positions of all P2 nodes
        # (ne, nq, 10, 3): dN_a/dX_J on the reference configuration
        self.grad = np.ascontiguousarray(
            np.stack([self.ubasis.basis[a][0].grad for a in range(10)]).transpose(2, 3, 0, 1)
        )
        self.dx = np.ascontiguousarray(self.ubasis.dx)  # (ne, nq): |det DF| w
        self.pvalues = np.stack(
            [np.asarray(self.pbasis.basis[m][0])[0] for m in range(4)], axis=1
        )  # (nq, 4)
        self.element_nodes = self.ubasis.element_dofs.T.astype(np.int64)  # (ne, 10)
        udofs = (3 * self.element_nodes[:, :, None] + np.arange(3)).reshape(-1, 30)
        pdofs = self.n_u + self.pbasis.element_dofs.T.astype(np.int64)
        self.element_dofs = np.hstack([udofs, pdofs])  # (ne, 34): local order 3a+i, then pressure
        self.pressure_mass = np.einsum("eq,qm,qn->emn", self.dx, self.pvalues, self.pvalues)
        self._build_pattern()

    @property
    def n_elements(self) -> int:
        return self.element_dofs.shape[0]

    def _build_pattern(self) -> None:
        local_rows, local_cols = np.triu_indices(34)
        # position of each local upper-triangle entry (l1 <= l2) in
        # [K_uu (30x30), K_up (30x4), K_pp (4x4)]
        lr, lc = local_rows, local_cols
        self._upper_from_blocks = np.where(
            lc < 30,
            30 * lr + lc,
            np.where(lr < 30, 900 + 4 * lr + (lc - 30), 1020 + 4 * (lr - 30) + (lc - 30)),
        )
        g1 = self.element_dofs[:, local_rows]
        g2 = self.element_dofs[:, local_cols]
        keys = np.minimum(g1, g2) * self.n + np.maximum(g1, g2)
        unique_keys, inverse = np.unique(keys.ravel(), return_inverse=True)
        self.entry_map = inverse.reshape(keys.shape).astype(
            np.int64
        )  # int64: bincount would convert int32 per call
        rows = unique_keys // self.n
        cols = unique_keys % self.n
        self.nnz = unique_keys.size
        indptr = np.zeros(self.n + 1, dtype=np.int64)
        np.add.at(indptr, rows + 1, 1)
        self.indptr = np.cumsum(indptr).astype(np.int32)
        self.indices = cols.astype(np.int32)
        self.pattern_keys = unique_keys
        self.diagonal_positions = self.positions(np.arange(self.n), np.arange(self.n))

    def positions(self, rows: np.ndarray, cols: np.ndarray) -> np.ndarray:
        """Positions in the CSR data of the upper-triangle entries ``(min(r,c), max(r,c))``."""
        r = np.minimum(rows, cols).astype(np.int64)
        c = np.maximum(rows, cols).astype(np.int64)
        keys = r * self.n + c
        pos = np.searchsorted(self.pattern_keys, keys)
        if np.any(pos >= self.nnz) or np.any(
            self.pattern_keys[np.minimum(pos, self.nnz - 1)] != keys
        ):
            raise ValueError("entries outside the element sparsity pattern")
        return pos

    def centroid_mm(self, element: int) -> str:
        """Reference centroid of an element, formatted for messages."""
        x = self.mesh.p[:, self.mesh.t[:4, element]].mean(axis=1)
        return "(" + ", ".join(f"{v:.1f}" for v in x) + ")"

    def matrix(self, data: np.ndarray) -> sp.csr_matrix:
        """Upper-triangle CSR matrix with the precomputed pattern and the given values."""
        return sp.csr_matrix((data, self.indices, self.indptr), shape=(self.n, self.n))

    def assemble(
        self,
        u: np.ndarray,
        p: np.ndarray,
        material: Material,
        bulk_modulus_kpa: float | None,
        tangent: bool = True,
        load: float = 0.0,
    ) -> tuple[np.ndarray, np.ndarray | None]:
        """Residual ``[R_u, R_p]`` (mN, mm^3) and tangent CSR data (upper triangle) at ``(u, p)``.

        ``bulk_modulus_kpa=None`` is the exactly incompressible formulation (invariants of C);
        a number selects the nearly incompressible one (isochoric invariants, ``K_pp``). The law is
        evaluated chunk by chunk with the chunk's element slice (its per-element,
        per-quadrature-point data such as fibres) and the load parameter ``load`` (an active
        tension's time). Raises :class:`InadmissibleState` if ``J <= 0`` or the stress is not
        finite anywhere.
        """
        isochoric = bulk_modulus_kpa is not None
        inv_kappa = 0.0 if bulk_modulus_kpa is None else 1.0 / bulk_modulus_kpa
        residual = np.zeros(self.n)
        data = None
        values = (
            np.empty(self.entry_map.shape) if tangent else None
        )  # element upper-triangle entries
        u_nodes = u.reshape(-1, 3)
        for start in range(0, self.n_elements, self.chunk_elements):
            sl = slice(start, min(start + self.chunk_elements, self.n_elements))
            grad = self.grad[sl]
            w = self.dx[sl]
            ue = u_nodes[self.element_nodes[sl]]  # (ne, 10, 3)
            ne, nq = w.shape
            F = EYE + ue.transpose(0, 2, 1)[:, None] @ grad  # F_iJ = delta_iJ + u_ai dN_a/dX_J
            J, H = determinant_and_inverse_transpose(F)
            if not np.all(J > 0):  # J <= 0, or not a number (a state of overflowing displacements)
                bad = start + np.flatnonzero(~np.all(J > 0, axis=1))
                raise InadmissibleState(
                    f"J <= 0 in {bad.size} element(s) from {bad[0]} "
                    f"(first at {self.centroid_mm(bad[0])} mm)",
                    int(bad[0]),
                )
            pq = p[self.element_dofs[sl, 30:] - self.n_u] @ self.pvalues.T  # (ne, nq)
            P, A = stress_and_tangent(
                material, F, isochoric=isochoric, tangent=tangent, cells=sl, load=load
            )
            pJ = pq * J
            P = P - pJ[..., None, None] * H
            if not np.all(np.isfinite(P)):
                raise InadmissibleState("non-finite stress")
            # r_ai = sum_q w P_iJ dN_aJ
            ru = (P * w[..., None, None]).transpose(0, 2, 1, 3).reshape(
                ne, 3, nq * 3
            ) @ grad.reshape(ne, nq * 10, 3).reshape(ne, nq, 10, 3).transpose(0, 1, 3, 2).reshape(
                ne, nq * 3, 10
            )
            ru = ru.transpose(0, 2, 1).reshape(-1, 30)
            rp = -((w * (J - 1.0 + pq * inv_kappa)) @ self.pvalues)
            residual += np.bincount(
                self.element_dofs[sl].ravel(), np.hstack([ru, rp]).ravel(), minlength=self.n
            )
            if not tangent:
                continue
            # A - p d2J/dFdF, d2J = J (H_iJ H_kL - H_iL H_kJ), by broadcasting
            Ht = H.transpose(0, 1, 3, 2)
            A = A - pJ[..., None, None, None, None] * (
                H[..., :, :, None, None] * H[..., None, None, :, :]
                - H[..., :, None, None, :] * Ht[..., None, :, :, None]
            )
            # C[e,i,q,J,k,b] = A_iJkL dN_bL, laid out for the sum over (q, J)
            A = A.transpose(0, 2, 1, 3, 4, 5).reshape(ne, 3, nq, 9, 3)
            C = (A @ grad.transpose(0, 1, 3, 2)[:, None]).reshape(ne, 3, nq * 3, 30)
            wgrad = (grad * w[..., None, None]).transpose(0, 2, 1, 3).reshape(ne, 1, 10, nq * 3)
            kuu = (wgrad @ C).reshape(ne, 3, 10, 3, 10).transpose(0, 2, 1, 4, 3).reshape(ne, 30, 30)
            # K_up[a i, m] = -sum_q w J H_iJ dN_aJ N_m
            G = grad @ ((w * J)[..., None, None] * H).transpose(
                0, 1, 3, 2
            )  # (ne, nq, 10, 3): [a, i]
            kup = -(G.transpose(0, 2, 3, 1) @ self.pvalues)  # (ne, 10, 3, 4)
            blocks = np.concatenate(
                [
                    kuu.reshape(ne, 900),
                    kup.reshape(ne, 120),
                    -inv_kappa * self.pressure_mass[sl].reshape(ne, 16),
                ],
                axis=1,
            )
            assert values is not None
            values[sl] = blocks[:, self._upper_from_blocks]
        if tangent:
            assert values is not None
            data = np.bincount(self.entry_map.ravel(), values.ravel(), minlength=self.nnz)
        return residual, data


def _check_element_validity(mesh: MeshTet2, source: str | None) -> None:
    """Reject elements whose isoparametric Jacobian vanishes or changes sign inside the element.

    The determinant of the P2 map is sampled at the 10 nodes and the centroid of every element;
    a valid element has one sign throughout and no value near zero relative to its largest.
    """
    mapping = mesh._mapping()
    reference = np.hstack([ElementTetP2().doflocs.T, np.full((3, 1), 0.25)])
    DF = mapping.DF(reference)  # (3, 3, ne, 11)
    det = np.linalg.det(np.moveaxis(DF, (0, 1), (-2, -1)))
    scale = np.max(np.abs(det), axis=1)
    signed = det * np.sign(det[:, -1:])
    bad = np.flatnonzero(~(np.min(signed, axis=1) > 1e-8 * scale) | ~(scale > 0))
    if bad.size:
        centre = mesh.p[:, mesh.t[:, bad[0]]].mean(axis=1)
        raise InputError(
            source,
            "mesh",
            f"{bad.size} inverted or degenerate element(s) (Jacobian zero or changing sign); "
            f"first: element {bad[0]} near ({centre[0]:.3g}, {centre[1]:.3g}, {centre[2]:.3g}) mm",
        )
