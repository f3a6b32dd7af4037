"""Benchmark of the FE solver on the thick tube under Rivlin's extension-torsion.

Tube: inner radius 10 mm, outer 20 mm, length 50 mm, neo-Hookean mu = 10 kPa, stretch 1.2 and
twist 20 degrees in 5 increments, Rivlin's exact displacement on both end faces, lateral surfaces
free. For each mesh size it prints, per Newton iteration, the tangent assembly time, the linear
solve time (PARDISO numerical factorisation + solve), their ratio, the dofs and the peak resident
memory, then the whole solve's wall time (and its process CPU time, which other processes on the
same cores do not inflate) and the force/torque errors against the exact solution (and,
with ``--calculix``, CalculiX's wall time and errors on the same mesh; its peak memory is not
counted in ours, it runs as a separate process).
Each mesh size runs in its own process so that the peak memory belongs to that size alone.

    .venv/bin/python benchmarks/fe_solver.py                 # h = 5, 3, 2 mm
    .venv/bin/python benchmarks/fe_solver.py --h 1.43        # near the paper's mesh B (85 k tets)
    .venv/bin/python benchmarks/fe_solver.py --h 5 3 --calculix   # CalculiX's wall time beside ours
    env -u OPENBLAS_CORETYPE -u OPENBLAS_L2_SIZE .venv/bin/python benchmarks/fe_solver.py

Each finished mesh size is added to ``--record`` (default ``results/benchmarks/fe_solver.json``;
a rerun of a size, with or without CalculiX, replaces its entry); ``--docs`` writes the record's
table into docs/verification.md (block ``verification:rivlin``) and runs nothing if no ``--h`` is
given:

    .venv/bin/python benchmarks/fe_solver.py --docs
"""

from __future__ import annotations

import argparse
import json
import resource
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
RECORD = ROOT / "results" / "benchmarks" / "fe_solver.json"


def run_one(h_mm: float, linear_solver: str, calculix: bool) -> dict:
    from json_record import thread_settings

    from cardiocal.fe import NeoHookean, Options, PrescribedDisplacement, reaction
    from cardiocal.fe.solver import Problem
    from cardiocal.mesh import primitives
    from cardiocal.verification.exact import RivlinExtensionTorsion

    exact = RivlinExtensionTorsion(
        10.0, 20.0, 50.0, 1.2, np.deg2rad(20.0) / 50.0, inner_radius_mm=10.0
    )
    t0 = time.perf_counter()
    mesh = primitives.thick_tube(10.0, 20.0, 50.0, h_mm)
    t_mesh = time.perf_counter() - t0

    def prescribed(X: np.ndarray, t: float) -> np.ndarray:
        return exact.displacement(X, t)

    t0 = time.perf_counter()
    problem = Problem(
        mesh,
        NeoHookean(10.0),
        [PrescribedDisplacement("bottom", prescribed), PrescribedDisplacement("top", prescribed)],
        Options(linear_solver=linear_solver),
    )
    t_setup = time.perf_counter() - t0
    t0, c0 = time.perf_counter(), time.process_time()
    solution = problem.solve(np.linspace(0.2, 1.0, 5))
    t_solve, c_solve = time.perf_counter() - t0, time.process_time() - c0
    force, moment = reaction(solution, "top")
    ccx = {}
    if calculix:
        from cardiocal.verification.calculix import run_calculix

        result = run_calculix(problem, 1.0, 10.0, "top", increments=10)
        x = (
            problem.space.nodes_mm[:, result.reaction_nodes].T
            + result.displacement_mm[result.reaction_nodes]
        )
        ccx = {
            "calculix_s": result.wall_s,
            "calculix_force_relative_error": float(
                result.reaction_mn.sum(axis=0)[2] / exact.axial_force_mn - 1.0
            ),
            "calculix_torque_relative_error": float(
                np.cross(x, result.reaction_mn).sum(axis=0)[2] / exact.torque_mn_mm - 1.0
            ),
        }
    return {
        **ccx,
        "threads": thread_settings(),
        "h_mm": h_mm,
        "elements": problem.space.n_elements,
        "dofs": int(problem.space.n),
        "mesh_s": t_mesh,
        "setup_s": t_setup,
        "solve_s": t_solve,
        "solve_cpu_s": c_solve,
        "peak_rss_gb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024**2,
        "force_relative_error": float(force[2] / exact.axial_force_mn - 1.0),
        "torque_relative_error": float(moment[2] / exact.torque_mn_mm - 1.0),
        "cutbacks": solution.cutbacks,
        "iterations": [
            {
                "step": r.step,
                "iteration": r.iteration,
                "assembly_s": r.assembly_s,
                "solve_s": r.solve_s,
                "line_search_s": r.line_search_s,
            }
            for r in solution.iterations
        ],
    }


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument(
        "--h", type=float, nargs="+", help="mesh sizes in mm (default 5, 3, 2; none with --docs)"
    )
    parser.add_argument("--linear-solver", default="pardiso", choices=["pardiso", "scipy"])
    parser.add_argument(
        "--calculix",
        action="store_true",
        help="also solve with CalculiX (ccx, C3D10, K = 1000 mu) on the same mesh",
    )
    parser.add_argument("--record", type=Path, default=RECORD, help="JSON record of the runs")
    parser.add_argument(
        "--docs", action="store_true", help="write the record's table into docs/verification.md"
    )
    parser.add_argument("--single", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.h is None:
        args.h = [] if args.docs else [5.0, 3.0, 2.0]
    if args.single:
        print(json.dumps(run_one(args.h[0], args.linear_solver, args.calculix)))
        return
    summary = []
    for h in args.h:
        out = subprocess.run(
            [
                sys.executable,
                __file__,
                "--single",
                "--h",
                str(h),
                "--linear-solver",
                args.linear_solver,
            ]
            + (["--calculix"] if args.calculix else []),
            check=True,
            capture_output=True,
            text=True,
        )
        result = json.loads(out.stdout.strip().splitlines()[-1])
        summary.append(result)
        record(args.record, result)
        print(f"\nh = {h} mm: {result['elements']} tets, {result['dofs']} dofs")
        print(
            f"{'step':>4} {'it':>3} {'assembly_s':>10} {'solve_s':>8} {'ratio':>6} {'search_s':>8}"
        )
        for r in result["iterations"]:
            print(
                f"{r['step']:>4} {r['iteration']:>3} {r['assembly_s']:>10.3f} {r['solve_s']:>8.3f} "
                f"{r['assembly_s'] / r['solve_s']:>6.2f} {r['line_search_s']:>8.3f}"
            )
    print(
        f"\n{'h_mm':>5} {'tets':>7} {'dofs':>7} {'iters':>5} {'mesh_s':>7} {'setup_s':>7} "
        f"{'solve_s':>8} {'cpu_s':>7} {'peak_GB':>7} {'force_err':>10} {'torque_err':>10}"
    )
    for r in summary:
        print(
            f"{r['h_mm']:>5.2f} {r['elements']:>7} {r['dofs']:>7} {len(r['iterations']):>5} "
            f"{r['mesh_s']:>7.1f} {r['setup_s']:>7.1f} {r['solve_s']:>8.1f} "
            f"{r['solve_cpu_s']:>7.1f} {r['peak_rss_gb']:>7.2f} {r['force_relative_error']:>10.2e} "
            f"{r['torque_relative_error']:>10.2e}"
        )
        if "calculix_s" in r:
            print(
                f"{'':>5} CalculiX on the same mesh: {r['calculix_s']:.1f} s, force error "
                f"{r['calculix_force_relative_error']:.2e}, torque error "
                f"{r['calculix_torque_relative_error']:.2e}"
            )
    if args.docs:
        from doc_blocks import write_block

        runs = json.loads(args.record.read_text()) if args.record.exists() else []
        if not runs:
            sys.exit(f"{args.record}: no recorded runs")
        write_block(ROOT / "docs" / "verification.md", "verification:rivlin", markdown(runs))


def record(path: Path, run: dict) -> None:
    """Add ``run`` to the JSON record at ``path``, replacing the run of the same mesh size and
    solvers."""
    from json_record import add_to_record

    add_to_record(path, run, lambda r: (r["h_mm"], "calculix_s" in r))


def markdown(runs: list[dict]) -> str:
    """The docs table: one row a mesh size (this solver alone), then the runs beside CalculiX."""
    threads = {v for r in runs for v in r.get("threads", {}).values() if v is not None}
    lines = [
        f"Threads a run: {', '.join(sorted(threads)) or 'unset (all cores)'}.",
        "",
        "| h (mm) | tetrahedra | unknowns | Newton | solve wall s (CPU s) | peak GB "
        "| force error | torque error | per iteration: assembly / solve (s) |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for r in sorted((r for r in runs if "calculix_s" not in r), key=lambda r: -r["h_mm"]):
        assembly = [i["assembly_s"] for i in r["iterations"]]
        solve = [i["solve_s"] for i in r["iterations"]]
        lines.append(
            f"| {r['h_mm']:g} | {r['elements']:,} | {r['dofs']:,} | {len(r['iterations'])} "
            f"| {r['solve_s']:.1f} ({r['solve_cpu_s']:.1f}) | {r['peak_rss_gb']:.2f} "
            f"| {r['force_relative_error']:.1e} | {r['torque_relative_error']:.1e} "
            f"| {min(assembly):.2f}-{max(assembly):.2f} / {min(solve):.2f}-{max(solve):.2f} |"
        )
    beside = sorted((r for r in runs if "calculix_s" in r), key=lambda r: -r["h_mm"])
    if beside:
        lines += [
            "",
            "Beside CalculiX (C3D10, K = 1000 mu) on the same mesh, in the same run: "
            + "; ".join(
                f"h = {r['h_mm']:g} mm this solver {r['solve_s']:.1f} s against CalculiX's "
                f"{r['calculix_s']:.1f} s (CalculiX's force error "
                f"{r['calculix_force_relative_error']:.1e}, torque error "
                f"{r['calculix_torque_relative_error']:.1e})"
                for r in beside
            )
            + ".",
        ]
    return "\n".join(lines)


if __name__ == "__main__":
    main()
