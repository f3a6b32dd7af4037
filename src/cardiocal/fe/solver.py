"""Quasi-static Newton solver with line search, load-step cut-back/regrowth and extrapolation.

Each load step ``t_k`` is reached from the last converged state by Newton's method on the mixed
residual (:mod:`cardiocal.fe.assembly`) with the consistent tangent (Zhu et al. 2014, section 4).

* Initial guess: the last converged states extrapolated to the new load parameter (the Lagrange
  polynomial through the last ``extrapolation_order + 1`` of them, quadratic by default: its error
  O(dt^3) instead of the linear guess's O(dt^2) saves Newton iterations on a smooth drive);
  the first iteration imposes the Dirichlet increment through the linearised system
  (``K_ff du_f = -R_f - K_fd du_d``), so boundary elements are not distorted by a jump.
* Convergence (the paper's tolerances as defaults): the free displacement residual is below
  ``relative_tolerance`` times the norm of the internal force vector over all displacement dofs
  (reactions included: the load scale of the current state) or below ``absolute_tolerance`` (mN),
  and the incompressibility residual ``int dp (J - 1) dV`` is below ``relative_tolerance`` times
  the body's volume (or ``absolute_tolerance`` mm^3).
* Line search: backtracking (halving) until the scaled residual norm decreases (Armijo with
  ``c = 1e-4``); states with ``J <= 0`` are rejected the same way.
* Cut-back: an increment that does not converge in ``max_iterations`` (or whose line search fails)
  is halved and retried, up to ``max_cutbacks`` times in a row and never below the nominal step over
  2^``max_cutbacks``; after a success the increment doubles again, capped at the nominal step. A
  step that still fails raises :class:`ConvergenceError` naming it.
* Linear systems: the symmetric indefinite saddle-point tangent (PARDISO ``mtype -2`` or SuperLU,
  :mod:`cardiocal.fe.linear`); with follower pressures (:mod:`cardiocal.fe.loads`) the tangent's
  skew part is added and the system factorised as unsymmetric. On large systems (from
  ``Options.reuse_from_dofs`` unknowns) a factorisation is reused across iterations and load
  steps as the preconditioner of GMRES on the current tangent and refreshed when GMRES slows
  (``Options.reuse_factorisation``, ``Options.krylov``); on small ones a factorisation costs only
  a few solves with it and each iteration factorises afresh. The convergence test above is the
  same either way, so every step meets the same tolerance. Dirichlet dofs are kept in the
  matrix as identity rows and columns so that the sparsity pattern, hence PARDISO's symbolic
  analysis, is the same in every iteration of the whole solve.
"""

from __future__ import annotations

import logging
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
import scipy.linalg
import scipy.sparse as sp
from skfem import BilinearForm, ElementTetP2, ElementVector, MeshTet2
from skfem.helpers import dot
from tqdm import tqdm

from cardiocal.errors import ConvergenceError, InputError
from cardiocal.fe.assembly import InadmissibleState, MixedSpace
from cardiocal.fe.boundary import BoundaryCondition, Pressure, Spring
from cardiocal.fe.facets import facet_basis
from cardiocal.fe.linear import LINEAR_SOLVERS, KrylovSettings, make_linear_solver
from cardiocal.fe.loads import FollowerPressure
from cardiocal.fe.materials import Material, stress_and_tangent

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class Options:
    """Solver settings; the defaults are the paper's tolerances (Zhu et al. 2014, section 4)."""

    relative_tolerance: float = 1e-8
    absolute_tolerance: float = 1e-10
    max_iterations: int = 20
    line_search_halvings: int = 6
    max_cutbacks: int = 8
    #: ``pardiso`` (MKL, through pypardiso) or ``scipy`` (SuperLU, the fallback)
    linear_solver: str = "pardiso"
    #: reuse factorisations as GMRES preconditioners (inexact Newton-Krylov); False:
    #: factorise every iteration
    reuse_factorisation: bool = True
    #: reuse only from this many unknowns (below, a factorisation costs a few of its solves:
    #: measured 5x at 14 k dofs, so GMRES with a stale factorisation does not pay)
    reuse_from_dofs: int = 100_000
    krylov: KrylovSettings = KrylovSettings()
    #: ``None``: exactly incompressible (J = 1 weakly, pressure as Lagrange multiplier); a number
    #: (kPa): nearly incompressible with volumetric energy kappa/2 (J - 1)^2 in the mixed form
    bulk_modulus_kpa: float | None = None
    #: 2: the 4-point rule, full integration of straight P2 stiffness (as C3D10); 4: 11 points
    quadrature_order: int = 2
    chunk_elements: int = 2000
    #: polynomial order of the initial guess in the load parameter: 0 the last state, 1 linear
    #: through the last two, 2 quadratic through the last three (fewer states at the start)
    extrapolation_order: int = 2
    #: show a progress bar over load steps; ``None`` = only when stderr is a terminal
    progress: bool | None = None

    @classmethod
    def from_config(cls, section: dict) -> Options:
        """Options from a config ``solver`` section (keys as the fields; ``krylov`` a mapping)."""
        values = dict(section)
        if "krylov" in values:
            values["krylov"] = KrylovSettings(**values["krylov"])
        return cls(**values)

    def __post_init__(self) -> None:
        if self.linear_solver not in LINEAR_SOLVERS:
            raise InputError(
                None,
                "fe.linear_solver",
                f"must be one of {', '.join(LINEAR_SOLVERS)}, got {self.linear_solver!r}",
            )
        for name in ("relative_tolerance", "absolute_tolerance"):
            if not getattr(self, name) > 0:
                raise InputError(None, f"fe.{name}", f"must be positive, got {getattr(self, name)}")
        if self.extrapolation_order not in (0, 1, 2):
            raise InputError(
                None,
                "fe.extrapolation_order",
                f"must be 0, 1 or 2, got {self.extrapolation_order!r}",
            )
        if self.bulk_modulus_kpa is not None and not self.bulk_modulus_kpa > 0:
            raise InputError(
                None,
                "fe.bulk_modulus_kpa",
                f"must be positive or null, got {self.bulk_modulus_kpa}",
            )


@dataclass(frozen=True)
class IterationRecord:
    """One Newton iteration: residual norms at its start, step length taken, and timings."""

    step: int
    load: float
    iteration: int
    residual_u_mn: float
    residual_p_mm3: float
    step_length: float
    assembly_s: float  # residual + tangent at the iterate
    #: linear solve: numerical factorisation and/or GMRES (analysis excluded after the first call)
    solve_s: float
    line_search_s: float  # residual-only evaluations of the trial states
    factorised: bool  # the tangent of this iteration was factorised afresh
    krylov_iterations: int  # GMRES iterations (0: direct solve with a fresh factorisation)


@dataclass
class Solution:
    """Converged states at the requested load steps (reference state not included)."""

    space: MixedSpace
    material: Material
    bulk_modulus_kpa: float | None
    times: np.ndarray  # (n_steps,)
    displacement_mm: np.ndarray  # (n_steps, n_nodes, 3) at the P2 nodes (space.nodes_mm)
    pressure_kpa: np.ndarray  # (n_steps, n_vertices)
    reaction_mn: (
        np.ndarray
    )  # (n_steps, n_nodes, 3): nodal residual: support reactions on Dirichlet nodes, ~0 elsewhere
    #: (n_steps, 2): converged |R_u| / internal-force norm and |R_p| / body volume at each step
    relative_residuals: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    iterations: list[IterationRecord] = field(default_factory=list)
    cutbacks: int = 0
    factorisations: int = 0


class _IncrementFailed(Exception):
    """An increment that did not converge; ``element``: the inverted element of its last rejected
    trial, if one was rejected for J <= 0."""

    def __init__(self, message: str, element: int | None = None):
        super().__init__(message)
        self.element = element


class Problem:
    """A mesh, a material, boundary conditions and options, with the precomputed discretisation."""

    def __init__(
        self,
        mesh: MeshTet2,
        material: Material,
        bcs: Sequence[BoundaryCondition],
        options: Options = Options(),
        source: str | None = None,
        space: MixedSpace | None = None,
    ):
        """``space``: the discretisation of ``mesh`` of another problem with the same options,
        reused (problems that differ only in their parameters, e.g.
        :func:`cardiocal.fe.sensitivities`)."""
        self.options = options
        self.material = material
        self.bcs = list(bcs)
        self.source = source
        if space is not None and space.mesh is not mesh:
            raise InputError(source, "space", "was built on another mesh")
        self.space = space or MixedSpace(
            mesh,
            intorder=options.quadrature_order,
            chunk_elements=options.chunk_elements,
            source=source,
        )
        space = self.space
        self.volume_mm3 = float(space.dx.sum())
        self._dirichlet = []  # (bc, node indices, dofs (n_nodes, n_comp))
        dirichlet_dofs = []
        spring = sp.csr_matrix((space.n_u, space.n_u))
        self._anchored: list[
            tuple[Spring, np.ndarray, np.ndarray, sp.csr_matrix]
        ] = []  # (spring, nodes, dofs (n_nodes, 3), matrix)
        self._pressures: list[FollowerPressure] = []
        fully_held: set[int] = set()
        for bc in self.bcs:
            facets = boundary_facets(mesh, bc.boundary, source)
            if isinstance(bc, Spring):
                matrix = _spring_matrix(mesh, facets, bc)
                spring = spring + matrix
                if bc.anchor is not None:
                    nodes = space.ubasis.get_dofs(facets).all()
                    self._anchored.append((bc, nodes, 3 * nodes[:, None] + np.arange(3), matrix))
                continue
            if isinstance(bc, Pressure):
                self._pressures.append(FollowerPressure(space, facets, bc))
                continue
            nodes = space.ubasis.get_dofs(facets).all()
            comps = np.asarray(bc.components, dtype=np.int64)
            if comps.size == 0 or np.any((comps < 0) | (comps > 2)):
                raise InputError(
                    source,
                    f"{type(bc).__name__}({bc.boundary}).components",
                    "must be a non-empty subset of (0, 1, 2)",
                )
            dofs = 3 * nodes[:, None] + comps[None, :]
            if comps.size == 3:
                fully_held.update(np.asarray(facets).tolist())
            self._dirichlet.append((bc, nodes, comps, dofs))
            dirichlet_dofs.append(dofs.ravel())
        self.dirichlet_dofs = (
            np.unique(np.concatenate(dirichlet_dofs)) if dirichlet_dofs else np.zeros(0, np.int64)
        )
        if options.bulk_modulus_kpa is None and fully_held.issuperset(
            mesh.boundary_facets().tolist()
        ):
            raise InputError(
                source,
                "bcs",
                "every boundary face has its whole displacement "
                "prescribed: the pressure of an exactly incompressible "
                "body is then undetermined; leave a face free or set bulk_modulus_kpa",
            )
        self.free = np.ones(space.n, dtype=bool)
        self.free[self.dirichlet_dofs] = False
        self._spring = spring.tocsr() if spring.nnz else None
        if self._spring is not None:
            coo = sp.triu(self._spring, format="coo")
            self._spring_positions = space.positions(coo.row, coo.col)
            self._spring_values = coo.data
        # CSR positions to clear for the constrained system
        rows = np.repeat(np.arange(space.n), np.diff(space.indptr))
        constrained = ~self.free
        self._clear = np.flatnonzero(constrained[rows] | constrained[space.indices])
        self._unit = space.diagonal_positions[self.dirichlet_dofs]

    def reference_state(self) -> np.ndarray:
        """The undeformed, stress-free state: ``u = 0`` and the pressure that balances ``P_W(I)``.

        With the invariants of C (exact incompressibility) an isotropic law has
        ``P_W(I) = (2 W_1 + 4 W_2) I`` (``mu I`` for neo-Hookean), balanced by
        ``p = 2 W_1 + 4 W_2``; with isochoric invariants ``P_W(I) = 0`` and ``p = 0``.
        """
        x = np.zeros(self.space.n)
        stress, _ = stress_and_tangent(
            self.material, np.eye(3)[None], self.options.bulk_modulus_kpa is not None, tangent=False
        )
        x[self.space.n_u :] = stress[0, 0, 0]
        return x

    def dirichlet_values(self, t: float) -> np.ndarray:
        """Prescribed displacement at the Dirichlet dofs (ordered as ``dirichlet_dofs``)
        at load ``t``."""
        values = np.zeros(self.space.n_u)
        for bc, nodes, comps, dofs in self._dirichlet:
            values[dofs] = self._nodal_displacement(
                bc.displacement, nodes, t, f"{type(bc).__name__}({bc.boundary})"
            )[comps].T
        return values[self.dirichlet_dofs]

    def anchor_force(self, t: float) -> np.ndarray:
        """``int k g.v dA`` (n_u,) of the springs' moving anchors at load ``t``
        (zero without any)."""
        force = np.zeros(self.space.n_u)
        for bc, nodes, dofs, matrix in self._anchored:
            anchor = np.zeros(self.space.n_u)
            anchor[dofs] = self._nodal_displacement(
                bc.anchor_displacement, nodes, t, f"Spring({bc.boundary}).anchor"
            ).T
            force += matrix @ anchor
        return force

    def _nodal_displacement(self, function, nodes: np.ndarray, t: float, field: str) -> np.ndarray:
        """``function(X, t)`` (3, n) at the reference positions of ``nodes``; a one-line error if it
        is not finite or has the wrong shape."""
        u = np.asarray(function(self.space.nodes_mm[:, nodes], t), dtype=float)
        if u.shape != (3, nodes.size) or not np.all(np.isfinite(u)):
            raise InputError(
                self.source,
                field,
                f"displacement at t={t} must be finite with shape (3, {nodes.size})",
            )
        return u

    def residual_and_tangent(
        self, x: np.ndarray, load: float, tangent: bool = True
    ) -> tuple[np.ndarray, np.ndarray | None, float, sp.csr_matrix | None]:
        """Residual, upper-triangle tangent data, the body's internal-force norm and
        the skew tangent.

        The residual includes springs (``int k (u - g).v dA``, ``g`` their anchors' displacement)
        and pressures; at Dirichlet dofs it is the support reaction.
        The norm of the body's own internal force vector (all displacement dofs) is the force scale
        of the relative convergence test. The skew part of the tangent (follower pressures only) is
        ``None`` when there is none.
        """
        space = self.space
        u = x[: space.n_u]
        residual, data = space.assemble(
            u, x[space.n_u :], self.material, self.options.bulk_modulus_kpa, tangent, load
        )
        body_force = _norm(residual[: space.n_u])
        if self._spring is not None:
            residual[: space.n_u] += self._spring @ u
            if self._anchored:
                residual[: space.n_u] -= self.anchor_force(load)
            if data is not None:
                data[self._spring_positions] += self._spring_values
        skew_parts = [
            part
            for pressure in self._pressures
            if (part := pressure.add(u, load, residual, data)) is not None
        ]
        skew = None
        if skew_parts:
            rows, cols, values = (np.concatenate(items) for items in zip(*skew_parts, strict=True))
            values = np.where(self.free[rows] & self.free[cols], values, 0.0)
            skew = sp.csr_matrix((values, (rows, cols)), shape=(space.n, space.n))
        return residual, data, body_force, skew

    def constrained_tangent(
        self, x: np.ndarray, load: float
    ) -> tuple[sp.csr_matrix, sp.csr_matrix | None]:
        """The tangent at state ``x`` and ``load`` as the Newton iterations factorise it: its upper
        triangle with the Dirichlet rows and columns replaced by identity ones, and the skew part
        (follower pressures only, else ``None``)."""
        _, data, _, skew = self.residual_and_tangent(x, load)
        assert data is not None
        return self._constrained(data), skew

    def _constrained(self, data: np.ndarray) -> sp.csr_matrix:
        """The upper-triangle tangent ``data`` with the Dirichlet rows and columns made
        identity (in place)."""
        data[self._clear] = 0.0
        data[self._unit] = 1.0
        return self.space.matrix(data)

    def _lift(
        self, data: np.ndarray, x: np.ndarray, load: float, lifted: np.ndarray, skew
    ) -> np.ndarray:
        """-K lifted, the force of the unconstrained tangent ``data`` (upper triangle, before
        :meth:`_constrained`) on values ``lifted`` at the Dirichlet dofs (zero elsewhere)."""
        matrix = self.space.matrix(data)
        force = -(matrix @ lifted + matrix.T @ lifted - matrix.diagonal() * lifted)
        if skew is not None:  # its constrained rows/columns were cleared; restore them for the lift
            force = force - self._full_skew(x, load) @ lifted
        return force

    def dirichlet_response(
        self, x: np.ndarray, load: float, change: np.ndarray, linear=None
    ) -> np.ndarray:
        """The linearised response of the converged state ``x`` to a change of the prescribed
        values: dx with dx = ``change`` at the Dirichlet dofs and K_ff dx_f = -K_fD change_D
        (``change``, (n,), is read at the Dirichlet dofs only). ``linear``: a direct factorisation
        to reuse (its ``factorise``/``solve``), else SuperLU or PARDISO as the options say."""
        D = self.dirichlet_dofs
        lifted = np.zeros(self.space.n)
        lifted[D] = change[D]
        _, data, _, skew = self.residual_and_tangent(x, load)
        assert data is not None
        rhs = self._lift(data, x, load, lifted, skew)
        rhs[D] = lifted[D]
        solver = linear or make_linear_solver(self.options.linear_solver).direct
        try:
            solver.factorise(self._constrained(data), skew)
            return solver.solve(rhs)
        finally:
            if linear is None:
                solver.close()

    def dirichlet_boundary_dofs(self, boundary: str) -> np.ndarray:
        """The prescribed dofs (n_nodes, n_components) of the Dirichlet condition on
        ``boundary``."""
        for bc, _, _, dofs in self._dirichlet:
            if bc.boundary == boundary:
                return dofs
        raise InputError(
            self.source, "boundary", f"{boundary!r} carries no prescribed displacement"
        )

    def solve(
        self,
        load_steps: Sequence[float] | np.ndarray,
        start: float = 0.0,
        guess: Solution | None = None,
    ) -> Solution:
        """Solve at each load parameter in ``load_steps`` starting from the undeformed
        state at ``start``.

        ``guess``: a solution at the same load steps (e.g. of the problem at nearby parameters),
        whose state at each step starts the Newton iterations of that step where its free residual
        is below the extrapolated guess's (a warm start:
        the converged state is the same, the iterations fewer)."""
        times = np.asarray(load_steps, dtype=float)
        if times.ndim != 1 or times.size == 0 or not np.all(np.isfinite(times)):
            raise InputError(
                self.source, "load_steps", "must be a non-empty 1-D sequence of finite numbers"
            )
        if guess is not None and not (
            guess.times.shape == times.shape
            and np.allclose(guess.times, times)
            and guess.displacement_mm.shape[1] * 3 == self.space.n_u
        ):
            raise InputError(
                self.source, "guess", "must be a solution on the same mesh at the same load steps"
            )
        if np.any(np.diff(np.concatenate([[start], times])) <= 0):
            raise InputError(
                self.source, "load_steps", f"must increase strictly from the start value {start}"
            )
        space = self.space
        opts = self.options
        reuse = opts.reuse_factorisation and space.n >= opts.reuse_from_dofs
        linear = make_linear_solver(opts.linear_solver, opts.krylov if reuse else None)
        history = [(float(start), self.reference_state())]
        out_u, out_p, out_f, out_r = [], [], [], []
        records: list[IterationRecord] = []
        cutbacks = 0
        show = sys.stderr.isatty() if opts.progress is None else opts.progress
        try:
            previous = float(start)
            increment = None
            for step, target in enumerate(tqdm(times, desc="load steps", disable=not show)):
                nominal = target - previous
                increment = nominal if increment is None else min(nominal, increment)
                current = previous
                halvings = 0
                while current < target:
                    close = target - (current + increment) <= 1e-12 * nominal
                    trial = target if close else current + increment
                    try:
                        warm = (
                            np.concatenate(
                                [guess.displacement_mm[step].ravel(), guess.pressure_kpa[step]]
                            )
                            if guess is not None and trial == target
                            else None
                        )
                        x, force, relative = self._increment(
                            history, trial, step, linear, records, warm
                        )
                    except _IncrementFailed as failure:
                        halvings += 1
                        cutbacks += 1
                        if (
                            halvings > opts.max_cutbacks
                            or increment <= nominal * 0.5**opts.max_cutbacks
                        ):
                            raise ConvergenceError(
                                f"load step {step} (load {target:g}): no convergence from "
                                f"load {current:g} after {opts.max_cutbacks} cut-backs "
                                f"(last increment {increment:.3g}): {failure}",
                                failure.element,
                            ) from None
                        increment *= 0.5
                        log.warning(
                            "step %d: cut back to increment %.3g (%s)", step, increment, failure
                        )
                        continue
                    history = (history + [(trial, x)])[-(opts.extrapolation_order + 1) :]
                    current = trial
                    halvings = 0
                    increment = min(2.0 * increment, nominal)
                previous = target
                x = history[-1][1]
                log.info(
                    "load step %d/%d (load %.4g) converged: relative residual %.2e / %.2e, "
                    "%d Newton iterations and %d factorisations so far",
                    step + 1,
                    times.size,
                    target,
                    relative[0],
                    relative[1],
                    len(records),
                    linear.stats.factorisations,
                )
                out_u.append(x[: space.n_u].reshape(-1, 3).copy())
                out_p.append(x[space.n_u :].copy())
                out_f.append(force.reshape(-1, 3))
                out_r.append(relative)
        finally:
            linear.close()
        return Solution(
            space=space,
            material=self.material,
            bulk_modulus_kpa=opts.bulk_modulus_kpa,
            times=times,
            displacement_mm=np.array(out_u),
            pressure_kpa=np.array(out_p),
            reaction_mn=np.array(out_f),
            relative_residuals=np.array(out_r),
            iterations=records,
            cutbacks=cutbacks,
            factorisations=linear.stats.factorisations,
        )

    def _increment(
        self,
        history,
        load: float,
        step: int,
        linear,
        records: list[IterationRecord],
        warm: np.ndarray | None = None,
    ):
        """Newton from the extrapolated guess (or ``warm``, where its free residual is the smaller)
        to ``load``: the state, its internal force and relative residuals."""
        opts = self.options
        n_u = self.space.n_u
        D = self.dirichlet_dofs
        target = self.dirichlet_values(load)
        guesses = [history[-1][1]]
        if len(history) > 1:
            guesses.insert(0, extrapolated(history, load))
        if warm is not None:
            guesses.insert(0, warm)
        starts = []
        for x in guesses:
            try:
                starts.append((x, *self.residual_and_tangent(x, load, tangent=False)))
            except InadmissibleState:
                continue
            if warm is None or len(starts) == 2:
                break
        if not starts:
            raise _IncrementFailed("the initial guess has inverted elements")
        # a warm start is taken only where its free residual is below the extrapolated guess's
        x, residual, _, force_scale, _ = min(starts, key=lambda start: _norm(start[1][self.free]))
        x = x.copy()
        data = None
        gap = target - x[D]
        satisfied = False
        for iteration in range(opts.max_iterations + 1):
            ru = residual[:n_u][self.free[:n_u]]
            rp = residual[n_u:]
            norm_u = _norm(ru)
            norm_p = _norm(rp)
            if (
                satisfied
                and norm_u <= max(opts.relative_tolerance * force_scale, opts.absolute_tolerance)
                and norm_p
                <= max(opts.relative_tolerance * self.volume_mm3, opts.absolute_tolerance)
            ):
                log.debug(
                    "step %d load %.4g converged: |R_u| %.3e mN |R_p| %.3e mm^3",
                    step,
                    load,
                    norm_u,
                    norm_p,
                )
                relative = (
                    norm_u / max(force_scale, opts.absolute_tolerance),
                    norm_p / self.volume_mm3,
                )
                return x, residual[:n_u].copy(), relative
            if iteration == opts.max_iterations:
                raise _IncrementFailed(
                    f"{opts.max_iterations} iterations, residual {norm_u:.3g} mN, {norm_p:.3g} mm^3"
                )
            t_assembly = time.perf_counter()
            residual, data, _, skew = self.residual_and_tangent(x, load)
            assert data is not None
            assembly_s = time.perf_counter() - t_assembly
            rhs = -residual
            if not satisfied:
                lifted = np.zeros(self.space.n)
                lifted[D] = gap
                rhs = rhs + self._lift(data, x, load, lifted, skew)
            rhs[D] = gap if not satisfied else 0.0
            t_solve = time.perf_counter()
            dx = linear.solve(
                self._constrained(data),
                rhs,
                skew,
                self._linear_tolerance(satisfied, norm_u, norm_p, force_scale),
            )
            solve_s = time.perf_counter() - t_solve
            if not np.all(np.isfinite(dx)):
                raise _IncrementFailed("the linear solve returned non-finite values")
            merit0 = self._merit(ru, rp, force_scale)
            alpha = 1.0
            inadmissible, rejected_element = "", None
            t_search = time.perf_counter()
            for _ in range(opts.line_search_halvings + 1):
                trial = x + alpha * dx
                if alpha == 1.0:
                    trial[D] = target
                try:
                    trial_residual, _, trial_scale, _ = self.residual_and_tangent(
                        trial, load, tangent=False
                    )
                except InadmissibleState as error:
                    inadmissible, rejected_element = (
                        f"; last rejected trial: {error}",
                        error.element,
                    )
                    alpha *= 0.5
                    continue
                merit = self._merit(
                    trial_residual[:n_u][self.free[:n_u]], trial_residual[n_u:], force_scale
                )
                if not satisfied or merit <= (1.0 - 1e-4 * alpha) * merit0 or merit0 == 0.0:
                    break
                alpha *= 0.5
            else:
                raise _IncrementFailed(
                    f"line search found no decrease of the residual{inadmissible}", rejected_element
                )
            search_s = time.perf_counter() - t_search
            records.append(
                IterationRecord(
                    step,
                    load,
                    iteration,
                    norm_u,
                    norm_p,
                    alpha,
                    assembly_s,
                    solve_s,
                    search_s,
                    linear.stats.factorised,
                    linear.stats.krylov_iterations,
                )
            )
            log.debug(
                "step %d load %.4g it %d |R_u| %.3e |R_p| %.3e alpha %.3g",
                step,
                load,
                iteration,
                norm_u,
                norm_p,
                alpha,
            )
            x, residual, force_scale = trial, trial_residual, trial_scale
            gap = target - x[D]
            satisfied = alpha == 1.0 or satisfied
        raise AssertionError("unreachable")

    def _full_skew(self, x: np.ndarray, load: float) -> sp.csr_matrix:
        """Skew tangent part of the pressures without clearing the constrained rows and columns."""
        scratch_residual = np.zeros(self.space.n)
        scratch_data = np.zeros(self.space.nnz)
        parts = [
            part
            for pressure in self._pressures
            if (part := pressure.add(x[: self.space.n_u], load, scratch_residual, scratch_data))
            is not None
        ]
        rows, cols, values = (np.concatenate(items) for items in zip(*parts, strict=True))
        return sp.csr_matrix((values, (rows, cols)), shape=(self.space.n, self.space.n))

    def _linear_tolerance(
        self, satisfied: bool, norm_u: float, norm_p: float, force_scale: float
    ) -> float:
        """Relative accuracy the linear solve needs (the forcing term of inexact Newton).

        A tenth of the Newton convergence threshold over the current residual, so the linear error
        never keeps an iteration from converging; between ``krylov.relative_tolerance`` and 1e-2.
        The iteration that imposes a step's Dirichlet increment solves to
        ``krylov.increment_relative_tolerance``: the Newton error it leaves (the square of the
        extrapolated guess's error; after it the free residual is 1e-3 to 1e-2 of the step's
        starting one on the phantom) is far above a stricter solve's. With the quadratic initial
        guess it took a cycle of case A on the default phantom mesh from 550 to 339 GMRES
        iterations (Newton 105 to 103; ``benchmarks/fe_phantom.py``, docs/phantom.md).
        """
        strictest = self.options.krylov.relative_tolerance
        if not satisfied:
            return max(strictest, self.options.krylov.increment_relative_tolerance)
        opts = self.options
        ratios = [
            max(opts.relative_tolerance * force_scale, opts.absolute_tolerance)
            / max(norm_u, 1e-300),
            max(opts.relative_tolerance * self.volume_mm3, opts.absolute_tolerance)
            / max(norm_p, 1e-300),
        ]
        return float(np.clip(0.1 * min(ratios), strictest, 1e-2))

    def _merit(self, ru: np.ndarray, rp: np.ndarray, force_scale: float) -> float:
        scale_u = max(force_scale, self.options.absolute_tolerance)
        return float(np.hypot(_norm(ru) / scale_u, _norm(rp) / self.volume_mm3))


def extrapolated(history: list[tuple[float, np.ndarray]], load: float) -> np.ndarray:
    """The Lagrange polynomial through the states ``history`` [(load_k, x_k)] at ``load``:
    x = sum_k x_k prod_{j != k} (load - load_j) / (load_k - load_j)."""
    loads = [t for t, _ in history]
    weights = [
        np.prod([(load - tj) / (tk - tj) for j, tj in enumerate(loads) if j != k])
        for k, tk in enumerate(loads)
    ]
    return sum(w * x for w, (_, x) in zip(weights, history, strict=True))


def _norm(vector: np.ndarray) -> float:
    """Euclidean norm by BLAS nrm2, which scales instead of squaring: a rejected line-search trial
    can carry residuals near 1e160, whose squares overflow ``np.linalg.norm``."""
    return float(scipy.linalg.norm(vector, check_finite=False))


def boundary_facets(mesh: MeshTet2, name: str, source: str | None = None) -> np.ndarray:
    """Facet indices of a named boundary; a one-line error if the name is unknown or empty."""
    known = sorted(mesh.boundaries or {})
    if name not in known:
        raise InputError(
            source,
            f"boundaries[{name!r}]",
            f"names no face of the mesh; known: {', '.join(known) or 'none'}",
        )
    facets = np.asarray(mesh.boundaries[name])
    if facets.size == 0:
        raise InputError(source, f"boundaries[{name!r}]", "has no facets")
    return facets


def _spring_matrix(mesh: MeshTet2, facets: np.ndarray, spring: Spring) -> sp.csr_matrix:
    """``int (k_t u.v + (k_n - k_t)(u.N)(v.N)) dA`` on the reference face (interleaved P2 dofs),
    integrated on the curved P2 facets (:func:`cardiocal.fe.facets.facet_basis`, whose inverse
    map survives the curved elements at the segmented phantom's base and apex rims)."""
    basis = facet_basis(mesh, facets, ElementVector(ElementTetP2()))
    kn = spring.normal_stiffness_kpa_per_mm
    kt = spring.tangential

    @BilinearForm
    def form(u, v, w):
        return kt * dot(u, v) + (kn - kt) * dot(u, w.n) * dot(v, w.n)

    return form.assemble(basis).tocsr()


def solve_quasistatic(
    mesh: MeshTet2,
    material: Material,
    bcs: Sequence[BoundaryCondition],
    load_steps: Sequence[float] | np.ndarray,
    options: Options = Options(),
    start: float = 0.0,
    source: str | None = None,
) -> Solution:
    """Solve the quasi-static problem at each load step (see :class:`Problem`)."""
    return Problem(mesh, material, bcs, options, source).solve(load_steps, start)
