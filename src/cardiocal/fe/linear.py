"""Direct solvers for the symmetric indefinite saddle-point system, given as its upper triangle.

``pardiso``: MKL PARDISO through pypardiso with matrix type -2 (real symmetric indefinite,
Bunch-Kaufman pivoting). PARDISO reads only the upper triangle in CSR and needs every diagonal
entry present (the zero pressure block's included), which :class:`~cardiocal.fe.assembly.MixedSpace`
guarantees. The sparsity pattern is fixed for a whole solve, so the symbolic analysis (phase 11,
fill-reducing ordering) runs once and each Newton iteration runs only numerical factorisation and
solve (phase 23). pypardiso's public ``solve`` always re-runs the analysis (phase 13), so its phase
setter and its ctypes call are used directly.

``scipy``: SciPy's SuperLU on the full matrix, the dependency-free fallback.

A skew part (the load stiffness of follower pressures) makes the system unsymmetric: it is added
to the full matrix and factorised as real unsymmetric (PARDISO matrix type 11, or SuperLU).
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from cardiocal.errors import ConvergenceError, InputError

LINEAR_SOLVERS = ("pardiso", "scipy")


class PardisoSolver:
    """PARDISO: analysis once per matrix type and pattern, factorisation + solve per call."""

    def __init__(self) -> None:
        import pypardiso

        self._solvers = {mtype: pypardiso.PyPardisoSolver(mtype=mtype) for mtype in (-2, 11)}
        self._analysed: dict[int, tuple[int, int]] = {}

    def solve(self, upper: sp.csr_matrix, rhs: np.ndarray, skew: sp.csr_matrix | None = None) -> np.ndarray:
        if skew is None:
            mtype, matrix = -2, upper
        else:
            mtype, matrix = 11, (_full(upper) + skew).tocsr()
            matrix.sort_indices()
        solver = self._solvers[mtype]
        matrix.has_sorted_indices = True
        solver._check_A(matrix)
        b = np.asfortranarray(rhs, dtype=np.float64)
        key = (matrix.shape[0], matrix.nnz)
        try:
            if self._analysed.get(mtype) != key:
                solver.set_phase(11)
                solver._call_pardiso(matrix, b)
                self._analysed[mtype] = key
            solver.set_phase(23)
            return solver._call_pardiso(matrix, b)
        except Exception as error:  # pypardiso raises its own error class with PARDISO's code
            raise ConvergenceError(f"PARDISO failed: {error}") from error

    def close(self) -> None:
        for mtype in list(self._analysed):
            self._solvers[mtype].free_memory(everything=True)
        self._analysed = {}


class ScipySolver:
    """SuperLU on the full symmetric matrix rebuilt from the upper triangle."""

    def solve(self, upper: sp.csr_matrix, rhs: np.ndarray, skew: sp.csr_matrix | None = None) -> np.ndarray:
        full = _full(upper) if skew is None else _full(upper) + skew
        try:
            return spla.splu(full.tocsc()).solve(rhs)
        except RuntimeError as error:
            raise ConvergenceError(f"SuperLU failed: {error}") from error

    def close(self) -> None:
        return None


def _full(upper: sp.csr_matrix) -> sp.csr_matrix:
    """The full symmetric matrix from its upper triangle."""
    return (upper + sp.triu(upper, k=1, format="csr").T).tocsr()


def make_linear_solver(name: str) -> PardisoSolver | ScipySolver:
    """The solver named in the options (``pardiso`` or ``scipy``)."""
    if name == "pardiso":
        return PardisoSolver()
    if name == "scipy":
        return ScipySolver()
    raise InputError(None, "fe.linear_solver", f"must be one of {', '.join(LINEAR_SOLVERS)}, got {name!r}")
