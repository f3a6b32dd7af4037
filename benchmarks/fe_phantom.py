r"""One phantom cycle (Zhu 2014, case A or B) at a mesh preset: fresh vs reused factorisations.

The mesh is built from the workflow's segmentation level set (``results/mesh/level.nii.gz``,
rule segment_mri) with the preset's settings from ``config/config.yaml`` and cached under
``results/benchmarks/``; the drive is the workflow's fitted apex motion
(``results/motion/case_<X>.h5``). The cycle is solved as rule simulate_phantom does (base fixed,
neo-Hookean mu from config, the configured time step and tolerances; the apex bond rigid, or
compliant with ``--apex-stiffness K`` kPa/mm, default
``phantom_fe.apex_attachment_stiffness_kpa_per_mm``), with

* ``reused``: Newton-Krylov, GMRES preconditioned by the last factorisation (whatever the size), or
* ``fresh``: a factorisation at every Newton iteration (``--fresh``).

It prints wall and CPU time, peak resident memory, the number of Newton iterations, of
factorisations and of GMRES iterations, the time split (tangent assembly, linear solves, line
search), the largest converged relative residual of any step against the tolerance, the marker
RMSE and w peak errors against the measured tracks (as rule compare_markers), the cavity volume
changes, the largest slip |u - g| of the apex face from the disk's motion, and the smallest J at
any element node over the cycle with the steps where an element folds (J <= 0 at a node, which the
solver's quadrature points miss: :func:`cardiocal.fe.post.folded_elements`). Each run is its own
process, so the peak memory is that run's alone.

    .venv/bin/python benchmarks/fe_phantom.py                       # default preset, case A, reused
    .venv/bin/python benchmarks/fe_phantom.py --preset paper         # ~85 k tets, ~400 k dofs
    .venv/bin/python benchmarks/fe_phantom.py --preset default --fresh
    .venv/bin/python benchmarks/fe_phantom.py --apex-stiffness 200 \
        --json results/benchmarks/fe_phantom_A_k200.json
    .venv/bin/python benchmarks/fe_phantom.py --quadrature-order 5   # 14-point rule, the fold test
    .venv/bin/python benchmarks/fe_phantom.py --min-jacobian-ratio 0 # the mesh as gmsh curves it
    env -u OPENBLAS_CORETYPE -u OPENBLAS_L2_SIZE \
        .venv/bin/python benchmarks/fe_phantom.py --preset paper

Needs ``results/mesh/level.nii.gz`` and ``results/motion/case_<X>.h5``: run
``.venv/bin/snakemake --cores 2 results/mesh/level.nii.gz results/motion/case_A.h5`` first.
Measured figures are in docs/phantom.md.
"""

from __future__ import annotations

import argparse
import json
import logging
import resource
import sys
import time
from dataclasses import asdict
from pathlib import Path

import numpy as np
import yaml

ROOT = Path(__file__).resolve().parents[1]


def build_preset_mesh(preset: str, config: dict, min_jacobian_ratio: float) -> Path:
    """The phantom mesh at a preset with its curved elements straightened at ``min_jacobian_ratio``
    (``mesh.surface``), built once and cached in results/benchmarks/ on one thread, as rule
    build_mesh does (gmsh's parallel meshing gives another mesh)."""
    from cardiocal.mesh.stage import run_build_mesh

    out = ROOT / "results" / "benchmarks" / f"phantom_mesh_{preset}_ratio{min_jacobian_ratio:g}.h5"
    if not out.exists():
        mesh_config = config["mesh"]
        settings = {
            **mesh_config["surface"],
            **mesh_config["presets"][preset],
            "min_jacobian_ratio": min_jacobian_ratio,
        }
        out.parent.mkdir(parents=True, exist_ok=True)
        run_build_mesh(
            "segmentation",
            ROOT / "results" / "mesh" / "level.nii.gz",
            out,
            out.with_suffix(".vtu"),
            out.with_suffix(".csv"),
            settings,
            mesh_config["import"]["tags"],
            {"preset": preset, "settings": settings},
            threads=1,
        )
    return out


def run_one(
    preset: str,
    case: str,
    fresh: bool,
    apex_stiffness: float | None,
    quadrature_order: int,
    mesh_path: Path | None,
    min_jacobian_ratio: float | None,
) -> dict:
    from threadpoolctl import threadpool_info

    from cardiocal.fe import NeoHookean, Options
    from cardiocal.fe.post import folded_elements
    from cardiocal.mesh import load_phantom_mesh
    from cardiocal.motion import RobustSplineSettings, read_apex_motion
    from cardiocal.phantom.drive import BaseSupport, apex_slip_mm
    from cardiocal.phantom.marker_store import screen_raw_markers
    from cardiocal.phantom.simulate import simulate_cycle
    from cardiocal.phantom.stage import PhantomSettings, marker_references

    config = yaml.safe_load((ROOT / "config" / "config.yaml").read_text())
    if min_jacobian_ratio is None:
        min_jacobian_ratio = config["mesh"]["surface"]["min_jacobian_ratio"]
    mesh, _ = load_phantom_mesh(mesh_path or build_preset_mesh(preset, config, min_jacobian_ratio))
    fe = config["phantom_fe"]
    settings = PhantomSettings.from_params(fe, config["motion"]["apex_marker"])
    options = Options.from_config(
        {
            **fe["solver"],
            "reuse_factorisation": not fresh,
            "reuse_from_dofs": 0,
            "progress": True,
            "quadrature_order": quadrature_order,
        }
    )
    raw = ROOT / config["data_dir"]
    screened = screen_raw_markers(
        raw / config["cases"][case]["markers"],
        raw / config["motion"]["cameras"],
        fe["markers"],
        RobustSplineSettings.from_config(config["motion"]["spline"]),
    )
    references = marker_references(mesh, screened, settings)
    motion = read_apex_motion(ROOT / "results" / "motion" / f"case_{case}.h5")
    wall0, cpu0 = time.perf_counter(), time.process_time()
    run = simulate_cycle(
        mesh,
        NeoHookean(settings.shear_modulus_kpa),
        motion,
        BaseSupport(None),
        references,
        settings.time_step_s,
        options,
        apex_stiffness_kpa_per_mm=apex_stiffness,
    )
    wall, cpu = time.perf_counter() - wall0, time.process_time() - cpu0
    solution = run.solution
    slip = apex_slip_mm(solution, motion)
    folds = folded_elements(solution)
    worst = int(np.argmin(folds.min_jacobian))
    comparison = compare_with_measurements(run, solution, motion, screened, settings)
    records = solution.iterations
    blas = sorted(
        {f"{info['internal_api']}:{info.get('architecture')}" for info in threadpool_info()}
    )
    return {
        "preset": preset if mesh_path is None else mesh_path.stem,
        "min_jacobian_ratio": None if mesh_path is not None else min_jacobian_ratio,
        "case": case,
        "strategy": "fresh" if fresh else "reused",
        "apex_stiffness_kpa_per_mm": "rigid" if apex_stiffness is None else apex_stiffness,
        "quadrature_order": quadrature_order,
        "tetrahedra": int(mesh.t.shape[1]),
        "dofs": int(solution.space.n),
        "steps": int(solution.times.size),
        "newton_iterations": len(records),
        "cutbacks": solution.cutbacks,
        "factorisations": solution.factorisations,
        "gmres_iterations": int(sum(r.krylov_iterations for r in records)),
        "assembly_s": float(sum(r.assembly_s for r in records)),
        "linear_solve_s": float(sum(r.solve_s for r in records)),
        "line_search_s": float(sum(r.line_search_s for r in records)),
        "wall_s": wall,
        "cpu_s": cpu,
        "peak_rss_gb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024**2,
        "largest_relative_residual": float(solution.relative_residuals.max()),
        "tolerance": float(options.relative_tolerance),
        "peak_w_mm": float(np.abs(run.marker_displacement_mm[:, :, 2]).max()),
        "apex_slip_max_mm": float(slip.max()),
        "apex_slip_mm": slip.tolist(),
        "min_node_jacobian": float(folds.min_jacobian[worst]),
        "min_node_jacobian_time_s": float(solution.times[worst]),
        "min_node_jacobian_centroid_mm": folds.centroid_mm[worst].round(2).tolist(),
        "folded_steps": int(folds.folded_steps.size),
        "mean_factorisation_solve_s": float(np.mean([r.solve_s for r in records if r.factorised])),
        "mean_gmres_solve_s": float(
            np.mean([r.solve_s for r in records if not r.factorised] or [np.nan])
        ),
        "iterations": [asdict(r) for r in records],
        "marker_ids": list(run.marker_ids),
        "marker_displacement_mm": run.marker_displacement_mm.tolist(),  # (time, marker, [u, v, w])
        "blas": blas,
        **comparison,
    }


def compare_with_measurements(run, solution, motion, screened, settings) -> dict:
    """What rule compare_markers reports for this run: marker RMSE and w peak errors against the
    measured tracks, and the cavity volume changes (Zhu 2014 eq. 13), min and max over the cycle."""
    from cardiocal.phantom.compare import marker_metrics
    from cardiocal.phantom.stage import cavity_volumes_mm3, with_apex_marker

    measured = screened.components()
    metrics = marker_metrics(with_apex_marker(run, motion, settings.apex_marker), measured)
    change = {}
    for name, volume in cavity_volumes_mm3(solution, settings.cavities).items():
        percent = 100.0 * (volume - volume[0]) / volume[0]
        change[name] = {
            "min": float(percent.min()),
            "max": float(percent.max()),
            "reference_mm3": float(volume[0]),
        }
    return {**metrics, "volume_change_percent": change}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--preset", default="default")
    parser.add_argument("--case", default="A")
    parser.add_argument("--fresh", action="store_true", help="factorise at every Newton iteration")
    parser.add_argument(
        "--apex-stiffness",
        default="config",
        metavar="K",
        help=(
            "compliant apex bond k in kPa/mm, or 'rigid' (default: "
            "phantom_fe.apex_attachment_stiffness_kpa_per_mm, null = rigid)"
        ),
    )
    parser.add_argument(
        "--quadrature-order",
        type=int,
        default=2,
        choices=(2, 5),
        help=(
            "the solver's rule: 2, 4 points a tetrahedron (the workflow's); 5, 14 points, all of "
            "positive weight (does a fold between the 4 points survive? scikit-fem's order 3 and 4 "
            "rules weigh the centroid negatively, so strain energy concentrated there lowers the "
            "discrete energy)"
        ),
    )
    parser.add_argument(
        "--min-jacobian-ratio",
        type=float,
        metavar="R",
        help=(
            "straighten the preset mesh's curved elements at this Jacobian ratio (default: "
            "mesh.surface.min_jacobian_ratio; 0: only inverted ones)"
        ),
    )
    parser.add_argument(
        "--mesh",
        type=Path,
        help="a mesh written by the mesh stage (.h5) instead of the preset's (named by its stem)",
    )
    parser.add_argument("--json", type=Path, help="also write the result here")
    args = parser.parse_args()
    if args.apex_stiffness == "config":
        apex_stiffness = yaml.safe_load((ROOT / "config" / "config.yaml").read_text())[
            "phantom_fe"
        ].get("apex_attachment_stiffness_kpa_per_mm")
    else:
        apex_stiffness = None if args.apex_stiffness == "rigid" else float(args.apex_stiffness)
    logging.basicConfig(
        level=logging.INFO, format="%(asctime)s %(message)s"
    )  # the solver logs every converged step
    result = run_one(
        args.preset,
        args.case,
        args.fresh,
        apex_stiffness,
        args.quadrature_order,
        args.mesh,
        args.min_jacobian_ratio,
    )
    for key, value in result.items():
        if key in (
            "marker_displacement_mm",
            "iterations",
            "rmse_mm",
            "max_error_mm",
            "w_peak_error_mm",
            "volume_change_percent",
            "apex_slip_mm",
        ):
            continue
        print(f"{key:>26}: {value:.4g}" if isinstance(value, float) else f"{key:>26}: {value}")
    every_step = "yes" if result["largest_relative_residual"] <= result["tolerance"] else "NO"
    print(f"every step meets the relative tolerance {result['tolerance']:g}: {every_step}")
    if args.json:
        args.json.write_text(json.dumps(result, indent=2))
    sys.stdout.flush()


if __name__ == "__main__":
    main()
