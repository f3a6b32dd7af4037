"""Linear solvers for the Newton systems of the symmetric indefinite saddle-point tangent.

The tangent arrives as its upper triangle in CSR (plus, with follower pressures, a skew part).

Direct factorisations (:class:`PardisoFactorisation`, :class:`SuperLUFactorisation`):

``pardiso``: MKL PARDISO through pypardiso with matrix type -2 (real symmetric indefinite,
Bunch-Kaufman pivoting). PARDISO reads only the upper triangle in CSR and needs every diagonal
entry present (the zero pressure block's included), which :class:`~cardiocal.fe.assembly.MixedSpace`
guarantees. The sparsity pattern is fixed for a whole solve, so the symbolic analysis (phase 11,
fill-reducing ordering) runs once; a factorisation is phase 22 and a solve with it phase 33.
Phase 33 adds iterative refinement (two steps on the phantom's paper mesh, 1.0-1.6 s per solve);
as a preconditioner, where GMRES does the correcting, the factors are applied alone by the
forward, diagonal and backward phases 331-333 (0.5-0.65 s; measured on the paper preset's
405 k-unknown tangent, 2 threads). pypardiso's public ``solve`` always re-runs the analysis
(phase 13), so its phase setter and its ctypes call are used directly. A skew part makes the system
unsymmetric: it is added to the full matrix and factorised as real unsymmetric (matrix type 11).
PARDISO keeps the thread count of its analysis for every later phase (changing it between phases,
e.g. one MKL thread for the solves, crashed it), so the solves run with the threads of
the factorisation.

``scipy``: SciPy's SuperLU on the full matrix, the dependency-free fallback.

Two strategies use them (:func:`make_linear_solver`):

* :class:`FreshFactorisation`: factorise the tangent of every Newton iteration.
* :class:`ReusedFactorisation`: inexact Newton-Krylov (Eisenstat and Walker 1996). Each system is
  solved by GMRES on the current tangent, preconditioned by the factorisation of an earlier
  tangent (of an earlier iteration or load step), to the relative tolerance the caller asks for
  (the Newton solver asks for just enough that the linear error stays below a tenth of its own
  convergence threshold); the tangent is refactorised at the next call when GMRES needed more than
  ``refresh_after_iterations`` iterations (the preconditioner has gone stale), and at once when it
  fails to converge in ``max_iterations``. The Newton convergence test is on the nonlinear
  residual, so the converged states meet the same tolerance as with fresh factorisations; only the
  work per iteration changes. The refresh rule counts iterations, not seconds, so that two runs
  take the same path and give the same numbers.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from cardiocal.errors import ConvergenceError, InputError

LINEAR_SOLVERS = ("pardiso", "scipy")


class PardisoFactorisation:
    """PARDISO: analysis once per matrix type and pattern, then factorisations and solves."""

    def __init__(self) -> None:
        import pypardiso

        self._solvers = {mtype: pypardiso.PyPardisoSolver(mtype=mtype) for mtype in (-2, 11)}
        self._analysed: dict[int, tuple[int, int]] = {}
        self._factorised: tuple[int, sp.csr_matrix] | None = None

    def factorise(self, upper: sp.csr_matrix, skew: sp.csr_matrix | None = None) -> None:
        """Numerical factorisation of the system (symbolic analysis only when the
        pattern is new)."""
        if skew is None:
            mtype, matrix = -2, upper
        else:
            mtype, matrix = 11, (full_matrix(upper) + skew).tocsr()
            matrix.sort_indices()
        matrix.has_sorted_indices = True
        solver = self._solvers[mtype]
        solver._check_A(matrix)
        key = (matrix.shape[0], matrix.nnz)
        if self._analysed.get(mtype) != key:
            self._call(solver, 11, matrix, np.zeros((matrix.shape[0], 1)))
            self._analysed[mtype] = key
        self._call(solver, 22, matrix, np.zeros((matrix.shape[0], 1)))
        self._factorised = (mtype, matrix)

    def solve(self, rhs: np.ndarray) -> np.ndarray:
        """Solve with the last factorisation (phase 33)."""
        assert self._factorised is not None
        mtype, matrix = self._factorised
        return self._call(self._solvers[mtype], 33, matrix, rhs)

    def apply(self, rhs: np.ndarray) -> np.ndarray:
        """The factors' inverse applied without iterative refinement (a preconditioner's solve).

        Symmetric indefinite: phases 331, 332, 333 (forward, block-diagonal, backward
        substitution); unsymmetric (a skew part): phase 33, whose refinement is then kept.
        """
        assert self._factorised is not None
        mtype, matrix = self._factorised
        solver = self._solvers[mtype]
        if mtype != -2:
            return self._call(solver, 33, matrix, rhs)
        for phase in (331, 332, 333):
            rhs = self._call(solver, phase, matrix, rhs)
        return rhs

    @staticmethod
    def _call(solver, phase: int, matrix: sp.csr_matrix, rhs: np.ndarray) -> np.ndarray:
        solver.set_phase(phase)
        try:
            return solver._call_pardiso(matrix, np.asfortranarray(rhs, dtype=np.float64))
        except Exception as error:  # pypardiso raises its own error class with PARDISO's code
            raise ConvergenceError(f"PARDISO failed (phase {phase}): {error}") from error

    def close(self) -> None:
        for mtype in list(self._analysed):
            self._solvers[mtype].free_memory(everything=True)
        self._analysed = {}
        self._factorised = None


class SuperLUFactorisation:
    """SuperLU on the full matrix rebuilt from the upper triangle (plus the skew part)."""

    def __init__(self) -> None:
        self._lu: spla.SuperLU | None = None

    def factorise(self, upper: sp.csr_matrix, skew: sp.csr_matrix | None = None) -> None:
        full = full_matrix(upper) if skew is None else full_matrix(upper) + skew
        try:
            self._lu = spla.splu(full.tocsc())
        except RuntimeError as error:
            raise ConvergenceError(f"SuperLU failed: {error}") from error

    def solve(self, rhs: np.ndarray) -> np.ndarray:
        assert self._lu is not None
        return self._lu.solve(rhs)

    apply = solve  # SuperLU does no iterative refinement

    def close(self) -> None:
        self._lu = None


def full_matrix(upper: sp.csr_matrix) -> sp.csr_matrix:
    """The full symmetric matrix from its upper triangle."""
    return (upper + sp.triu(upper, k=1, format="csr").T).tocsr()


def symmetric_operator(
    upper: sp.csr_matrix, skew: sp.csr_matrix | None = None
) -> spla.LinearOperator:
    """``x -> (U + U^T - diag(U)) x (+ S x)`` without forming the full matrix."""
    diagonal = upper.diagonal()
    upper_t = upper.T

    def matvec(x: np.ndarray) -> np.ndarray:
        x = np.ravel(x)
        y = upper @ x + upper_t @ x - diagonal * x
        return y if skew is None else y + skew @ x

    return spla.LinearOperator(upper.shape, matvec=matvec, dtype=np.float64)


@dataclass
class LinearStatistics:
    """What the linear solver did in its last call and in total."""

    factorised: bool = False  # last call factorised afresh
    krylov_iterations: int = 0  # GMRES iterations of the last call (0: direct solve)
    factorisations: int = 0


class FreshFactorisation:
    """Factorise every tangent and solve directly (exact Newton)."""

    def __init__(self, direct) -> None:
        self.direct = direct
        self.stats = LinearStatistics()

    def solve(
        self,
        upper: sp.csr_matrix,
        rhs: np.ndarray,
        skew: sp.csr_matrix | None = None,
        relative_tolerance: float | None = None,
    ) -> np.ndarray:
        self.direct.factorise(upper, skew)
        self.stats.factorised, self.stats.krylov_iterations = True, 0
        self.stats.factorisations += 1
        return self.direct.solve(rhs)

    def close(self) -> None:
        self.direct.close()


@dataclass(frozen=True)
class KrylovSettings:
    """Inexact Newton-Krylov with a reused factorisation as preconditioner (see
    module docstring)."""

    relative_tolerance: float = 1e-8  # GMRES ||b - A x|| <= tol ||b|| when the caller asks for none
    #: GMRES tolerance of a step's first Newton iteration (the one that imposes the Dirichlet
    #: increment, whose own linearisation error is far larger:
    #: :meth:`cardiocal.fe.Problem._linear_tolerance`)
    increment_relative_tolerance: float = 1e-4
    max_iterations: int = 60  # GMRES iterations before giving up and refactorising
    refresh_after_iterations: int = 12  # refactorise at the next call when a solve needed more


class ReusedFactorisation(FreshFactorisation):
    """GMRES preconditioned by the last factorisation, refreshed when convergence slows."""

    def __init__(self, direct, settings: KrylovSettings = KrylovSettings()) -> None:
        super().__init__(direct)
        self.settings = settings
        self._kind: bool | None = None  # whether the factorised system had a skew part
        self._stale = True

    def solve(
        self,
        upper: sp.csr_matrix,
        rhs: np.ndarray,
        skew: sp.csr_matrix | None = None,
        relative_tolerance: float | None = None,
    ) -> np.ndarray:
        """Solve to ``relative_tolerance`` (default: the settings'), refactorising as
        the policy says."""
        tolerance = (
            self.settings.relative_tolerance if relative_tolerance is None else relative_tolerance
        )
        if self._stale or self._kind != (skew is not None):
            return self._fresh(upper, rhs, skew)
        operator = symmetric_operator(upper, skew)
        preconditioner = spla.LinearOperator(
            upper.shape, matvec=lambda x: self.direct.apply(np.ravel(x)), dtype=np.float64
        )
        count = [0]

        def progress(_residual_norm: float) -> None:
            count[0] += 1

        settings = self.settings
        solution, info = spla.gmres(
            operator,
            rhs,
            rtol=tolerance,
            atol=0.0,
            restart=settings.max_iterations,
            maxiter=1,
            M=preconditioner,
            callback=progress,
            callback_type="pr_norm",
        )
        true_residual = np.linalg.norm(rhs - operator @ solution)
        if (
            info != 0
            or not np.all(np.isfinite(solution))
            or true_residual > 10 * tolerance * np.linalg.norm(rhs)
        ):
            return self._fresh(upper, rhs, skew)
        self.stats.factorised, self.stats.krylov_iterations = False, count[0]
        self._stale = count[0] > settings.refresh_after_iterations
        return solution

    def _fresh(self, upper, rhs, skew) -> np.ndarray:
        self._kind, self._stale = skew is not None, False
        return super().solve(upper, rhs, skew)


def make_linear_solver(
    name: str, reuse: KrylovSettings | None = None
) -> FreshFactorisation | ReusedFactorisation:
    """The direct solver named in the options (``pardiso`` or ``scipy``), fresh or reused."""
    direct: PardisoFactorisation | SuperLUFactorisation
    if name == "pardiso":
        direct = PardisoFactorisation()
    elif name == "scipy":
        direct = SuperLUFactorisation()
    else:
        raise InputError(
            None, "fe.linear_solver", f"must be one of {', '.join(LINEAR_SOLVERS)}, got {name!r}"
        )
    return FreshFactorisation(direct) if reuse is None else ReusedFactorisation(direct, reuse)
