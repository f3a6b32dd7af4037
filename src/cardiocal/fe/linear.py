"""Direct solvers for the symmetric indefinite saddle-point system, given as its upper triangle.

``pardiso``: MKL PARDISO through pypardiso with matrix type -2 (real symmetric indefinite,
Bunch-Kaufman pivoting). PARDISO reads only the upper triangle in CSR and needs every diagonal
entry present (the zero pressure block's included), which :class:`~cardiocal.fe.assembly.MixedSpace`
guarantees. The sparsity pattern is fixed for a whole solve, so the symbolic analysis (phase 11,
fill-reducing ordering) runs once and each Newton iteration runs only numerical factorisation and
solve (phase 23). pypardiso's public ``solve`` always re-runs the analysis (phase 13), so its phase
setter and its ctypes call are used directly.

``scipy``: SciPy's SuperLU on the full matrix, the dependency-free fallback.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from cardiocal.errors import ConvergenceError, InputError

LINEAR_SOLVERS = ("pardiso", "scipy")


class PardisoSolver:
    """PARDISO, symmetric indefinite, analysis once and factorisation + solve per call."""

    def __init__(self) -> None:
        import pypardiso

        self._solver = pypardiso.PyPardisoSolver(mtype=-2)
        self._analysed: tuple[int, int] | None = None

    def solve(self, upper: sp.csr_matrix, rhs: np.ndarray) -> np.ndarray:
        solver = self._solver
        upper.has_sorted_indices = True
        solver._check_A(upper)
        b = np.asfortranarray(rhs, dtype=np.float64)
        key = (upper.shape[0], upper.nnz)
        try:
            if self._analysed != key:
                solver.set_phase(11)
                solver._call_pardiso(upper, b)
                self._analysed = key
            solver.set_phase(23)
            return solver._call_pardiso(upper, b)
        except Exception as error:  # pypardiso raises its own error class with PARDISO's code
            raise ConvergenceError(f"PARDISO failed: {error}") from error

    def close(self) -> None:
        self._solver.free_memory(everything=True)
        self._analysed = None


class ScipySolver:
    """SuperLU on the full symmetric matrix rebuilt from the upper triangle."""

    def solve(self, upper: sp.csr_matrix, rhs: np.ndarray) -> np.ndarray:
        full = (upper + sp.triu(upper, k=1, format="csr").T).tocsc()
        try:
            return spla.splu(full).solve(rhs)
        except RuntimeError as error:
            raise ConvergenceError(f"SuperLU failed: {error}") from error

    def close(self) -> None:
        return None


def make_linear_solver(name: str) -> PardisoSolver | ScipySolver:
    """The solver named in the options (``pardiso`` or ``scipy``)."""
    if name == "pardiso":
        return PardisoSolver()
    if name == "scipy":
        return ScipySolver()
    raise InputError(None, "fe.linear_solver", f"must be one of {', '.join(LINEAR_SOLVERS)}, got {name!r}")
