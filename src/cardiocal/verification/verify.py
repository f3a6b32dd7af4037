"""Solver verifications run by ``cardiocal verify``: each writes ``<out_dir>/<name>.json``.

``rivlin``: the solid neo-Hookean cylinder under combined extension and torsion with Rivlin's
exact displacement on both end faces and a free lateral surface
(:mod:`cardiocal.verification.exact`), solved on a sequence of curved P2 meshes. Reported: the axial
force and torque on the top face against the closed form, the relative L2 displacement error, and
the observed convergence rate of the L2 error (P2 displacements: 3 expected) for
``h_eff = (V / n_elements)^(1/3)``.

``rivlin_tube``: the same for the thick-walled tube of the benchmark (inner 10, outer 20, length
50 mm, stretch 1.2, twist 20 degrees), both lateral surfaces free, at h = 5, 3 mm.

``calculix``: the tube with the phantom's kind of loading (base fixed, the other end turned and
pulled) against CalculiX on the same mesh (:mod:`cardiocal.verification.calculix`; needs ``ccx``).

``land2015``: the three problems of the Land et al. (2015) cardiac-mechanics benchmark (Guccione
law with fibres, active stress, follower pressure; :mod:`cardiocal.verification.land2015`) on a
sequence of meshes: ``land2015.json`` (the reported quantities at the finest mesh, dofs, the
study and its convergence, the reference values and their source), ``land2015_convergence.csv``
and ``.png``.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
from skfem import CellBasis, ElementTetP2

from cardiocal.fe.boundary import BoundaryCondition, Fixed, PrescribedDisplacement, RigidMotion
from cardiocal.fe.materials import NeoHookean
from cardiocal.fe.post import reaction
from cardiocal.fe.solver import Options, Problem, Solution, solve_quasistatic
from cardiocal.io import Meta, write_json
from cardiocal.mesh import primitives
from cardiocal.verification.exact import RivlinExtensionTorsion


@dataclass(frozen=True)
class RivlinCase:
    """One extension-torsion verification: geometry, law, final stretch and twist,
    loading, meshes."""

    mu_kpa: float = 10.0
    radius_mm: float = 10.0
    length_mm: float = 30.0
    stretch: float = 1.25
    twist_rad_per_mm_reference: float = np.deg2rad(30.0) / 30.0
    inner_radius_mm: float = 0.0
    load_steps: int = 4
    mesh_sizes_mm: tuple[float, ...] = (6.0, 4.0, 2.7)

    def exact(self) -> RivlinExtensionTorsion:
        return RivlinExtensionTorsion(
            self.mu_kpa,
            self.radius_mm,
            self.length_mm,
            self.stretch,
            self.twist_rad_per_mm_reference,
            self.inner_radius_mm,
        )

    def mesh(self, h_mm: float):
        if self.inner_radius_mm > 0:
            return primitives.thick_tube(self.inner_radius_mm, self.radius_mm, self.length_mm, h_mm)
        return primitives.solid_cylinder(self.radius_mm, self.length_mm, h_mm)


def l2_displacement_error(
    solution: Solution, exact: Callable[[np.ndarray], np.ndarray], step: int = -1
) -> tuple[float, float]:
    """``||u_h - u||_L2`` and ``||u||_L2`` (mm sqrt(mm^3)) by a 6th-order rule on
    the curved mesh."""
    space = solution.space
    basis = CellBasis(space.mesh, ElementTetP2(), intorder=6)
    u_nodes = solution.displacement_mm[step]
    uh = sum(
        u_nodes[space.element_nodes[:, a]].T[:, :, None] * np.asarray(basis.basis[a][0])[None]
        for a in range(10)
    )
    X = np.asarray(basis.global_coordinates())
    ue = exact(X.reshape(3, -1)).reshape(X.shape)
    return float(np.sqrt(np.sum(np.sum((uh - ue) ** 2, axis=0) * basis.dx))), float(
        np.sqrt(np.sum(np.sum(ue**2, axis=0) * basis.dx))
    )


def run_rivlin_case(case: RivlinCase, options: Options = Options()) -> dict:
    """Solve ``case`` on each mesh size; return the study table and the finest mesh's numbers."""
    exact = case.exact()
    loads = np.linspace(1.0 / case.load_steps, 1.0, case.load_steps)

    def prescribed(X: np.ndarray, t: float) -> np.ndarray:
        return exact.displacement(X, t)

    rows = []
    for h in case.mesh_sizes_mm:
        mesh = case.mesh(h)
        solution = solve_quasistatic(
            mesh,
            NeoHookean(case.mu_kpa),
            [
                PrescribedDisplacement("bottom", prescribed),
                PrescribedDisplacement("top", prescribed),
            ],
            loads,
            options,
        )
        force, moment = reaction(solution, "top")
        error, norm = l2_displacement_error(solution, exact.displacement)
        volume = float(solution.space.dx.sum())
        rows.append(
            {
                "h_mm": h,
                "h_eff_mm": (volume / solution.space.n_elements) ** (1.0 / 3.0),
                "elements": solution.space.n_elements,
                "dofs": solution.space.n,
                "axial_force_n": force[2] * 1e-3,
                "torque_n_mm": moment[2] * 1e-3,
                "axial_force_relative_error": force[2] / exact.axial_force_mn - 1.0,
                "torque_relative_error": moment[2] / exact.torque_mn_mm - 1.0,
                "displacement_l2_relative_error": error / norm,
                "newton_iterations": len(solution.iterations),
                "cutbacks": solution.cutbacks,
            }
        )
    h_eff = np.array([r["h_eff_mm"] for r in rows])
    err = np.array([r["displacement_l2_relative_error"] for r in rows])
    rates = np.log(err[:-1] / err[1:]) / np.log(h_eff[:-1] / h_eff[1:])
    finest = rows[-1]
    return {
        "mu_kpa": case.mu_kpa,
        "radius_mm": case.radius_mm,
        "inner_radius_mm": case.inner_radius_mm,
        "length_mm": case.length_mm,
        "stretch": case.stretch,
        "twist_rad_per_mm_reference": case.twist_rad_per_mm_reference,
        "axial_force_n": finest["axial_force_n"],
        "torque_n_mm": finest["torque_n_mm"],
        "dofs": finest["dofs"],
        "exact_axial_force_n": exact.axial_force_mn * 1e-3,
        "exact_torque_n_mm": exact.torque_mn_mm * 1e-3,
        "axial_force_relative_error": finest["axial_force_relative_error"],
        "torque_relative_error": finest["torque_relative_error"],
        "displacement_l2_relative_error": finest["displacement_l2_relative_error"],
        "displacement_l2_rates": rates.tolist(),
        "study": rows,
    }


def _write(out_dir: Path, name: str, case: RivlinCase) -> Path:
    path = Path(out_dir) / f"{name}.json"
    payload = run_rivlin_case(case)
    write_json(path, payload, Meta(params={"case": asdict(case), "options": asdict(Options())}))
    return path


def rivlin(out_dir: Path) -> Path:
    """Solid-cylinder extension-torsion study against Rivlin's closed form; writes
    ``rivlin.json``."""
    return _write(out_dir, "rivlin", RivlinCase())


def rivlin_tube(out_dir: Path, mesh_sizes_mm: Sequence[float] = (5.0, 3.0)) -> Path:
    """Thick-tube extension-torsion (the benchmark's loading) study; writes ``rivlin_tube.json``."""
    case = RivlinCase(
        radius_mm=20.0,
        inner_radius_mm=10.0,
        length_mm=50.0,
        stretch=1.2,
        twist_rad_per_mm_reference=np.deg2rad(20.0) / 50.0,
        load_steps=5,
        mesh_sizes_mm=tuple(mesh_sizes_mm),
    )
    return _write(out_dir, "rivlin_tube", case)


def calculix(out_dir: Path, h_mm: float = 5.0) -> Path:
    """Tube (inner 10, outer 20, length 50 mm), base fixed, top turned 20 degrees and pulled 10 mm:
    this solver (exactly incompressible) against CalculiX C3D10 (K = 1000 mu) on the same mesh;
    writes ``calculix.json`` with both reactions and the largest displacement difference.
    """
    from cardiocal.verification.calculix import run_calculix

    mu = 10.0
    bcs: list[BoundaryCondition] = [
        Fixed("bottom"),
        RigidMotion(
            "top",
            axis_point_mm=(0.0, 0.0, 0.0),
            axis_direction=(0.0, 0.0, 1.0),
            theta_rad=lambda t: t * np.deg2rad(20.0),
            w_mm=lambda t: 10.0 * t,
        ),
    ]
    mesh = primitives.thick_tube(10.0, 20.0, 50.0, h_mm)
    problem = Problem(mesh, NeoHookean(mu), bcs)
    start = time.perf_counter()
    solution = problem.solve(np.linspace(0.2, 1.0, 5))
    ours_s = time.perf_counter() - start
    ccx = run_calculix(problem, 1.0, mu, "top", increments=10)
    force, moment = reaction(solution, "top")
    x_ccx = (
        problem.space.nodes_mm[:, ccx.reaction_nodes].T + ccx.displacement_mm[ccx.reaction_nodes]
    )
    force_ccx = ccx.reaction_mn.sum(axis=0)
    moment_ccx = np.cross(x_ccx, ccx.reaction_mn).sum(axis=0)
    u = solution.displacement_mm[-1]
    difference = (
        np.linalg.norm(ccx.displacement_mm - u, axis=1).max() / np.linalg.norm(u, axis=1).max()
    )
    payload = {
        "h_mm": h_mm,
        "elements": problem.space.n_elements,
        "dofs": problem.space.n,
        "mu_kpa": mu,
        "calculix_bulk_modulus_kpa": 1000.0 * mu,
        "twist_deg": 20.0,
        "extension_mm": 10.0,
        "axial_force_n": force[2] * 1e-3,
        "torque_n_mm": moment[2] * 1e-3,
        "calculix_axial_force_n": force_ccx[2] * 1e-3,
        "calculix_torque_n_mm": moment_ccx[2] * 1e-3,
        "axial_force_relative_difference": force_ccx[2] / force[2] - 1.0,
        "torque_relative_difference": moment_ccx[2] / moment[2] - 1.0,
        "max_displacement_difference_relative": difference,
        "wall_s": ours_s,
        "calculix_wall_s": ccx.wall_s,
    }
    path = Path(out_dir) / "calculix.json"
    write_json(
        path, payload, Meta(params={"h_mm": h_mm, "mu_kpa": mu, "options": asdict(Options())})
    )
    return path


def land2015(out_dir: Path) -> Path:
    """Land et al. 2015 problems 1-3 on the refinement levels of
    :data:`cardiocal.verification.land2015.LEVELS`."""
    from cardiocal.verification import land2015 as benchmark

    rows = [
        benchmark.study_row(r)
        for problem, levels in benchmark.LEVELS.items()
        for r in benchmark.refinement_study(problem, levels)
    ]
    return benchmark.write_study(Path(out_dir), rows)[0]


VERIFICATIONS: dict[str, Callable[[Path], Path]] = {
    "rivlin": rivlin,
    "rivlin_tube": rivlin_tube,
    "calculix": calculix,
    "land2015": land2015,
}
