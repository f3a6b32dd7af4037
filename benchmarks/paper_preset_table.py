"""The paper preset's table of docs/phantom.md (block ``phantom:paper``) from the workflow's own
run on the overlay (``config/presets/paper.yaml``; run the command of "Paper preset" first):

    .venv/bin/python benchmarks/paper_preset_table.py           # rewrite the table in the docs
    .venv/bin/python benchmarks/paper_preset_table.py --print   # print it only

For each case, from the overlay's results folder: the mesh (tetrahedra), rule simulate_phantom's
wall time and peak memory (its ``benchmark:`` file), the cycle's Newton iterations,
cut-backs and factorisations, the largest converged relative residual of any step and the largest
relative change of the wall volume (incompressibility) and the smallest J at an element node
with the states where an element folds (J <= 0 at a node) from the FE case file, and the markers' w
RMSE and w peak errors from rule compare_markers; then the run's span (earliest job start to last
job end) and CPU time summed over its rules; and, with a default-preset run of
``benchmarks/fe_phantom.py --json`` at the same bond in results/benchmarks/apex_bond/, how far the
two meshes' markers differ.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
from doc_blocks import publish
from presets import preset_config
from workflow_table import budget, read_benchmarks

from cardiocal.mesh import load_phantom_mesh
from cardiocal.phantom.compare_store import read_marker_comparison
from cardiocal.phantom.fe_store import PhantomCase

ROOT = Path(__file__).resolve().parents[1]
DOC = ROOT / "docs" / "phantom.md"
OVERLAY = ROOT / "config" / "presets" / "paper.yaml"
DEFAULT_RUNS = ROOT / "results" / "benchmarks" / "apex_bond"


def bond_name(config: dict) -> str:
    """The apex bond of ``config`` in words."""
    k = config["phantom_fe"].get("apex_attachment_stiffness_kpa_per_mm")
    return "rigid" if k is None else f"k = {k:g} kPa/mm"


def table(config: dict) -> str:
    """The block: one row a case, the two meshes' agreement, then the run's span and CPU."""
    results = ROOT / config["results_dir"]
    mesh, _ = load_phantom_mesh(results / "mesh" / "phantom.h5")
    rows = read_benchmarks(results / "benchmarks")
    jobs = read_benchmarks(results / "benchmarks" / "simulate_phantom")  # {case_X: [its job]}
    lines = [
        f"Mesh: {mesh.t.shape[1]:,} tetrahedra; apex bond {bond_name(config)}; one thread a case, "
        "both cases side by side.",
        "",
        "| case | rule wall (min) | peak RSS (GB) | Newton it. (cut-backs) "
        "| factorisations | largest step residual | wall volume change | smallest node J (states "
        "folded) | w RMSE, markers 1-4 (mm) | w peak error, markers 1-4 (mm) |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    cases = {
        case: PhantomCase.read(results / "fe" / f"case_{case}.h5", states=True)
        for case in config["cases"]
    }
    for case, fe in cases.items():
        job = jobs[f"case_{case}"][0]
        wall = fe.wall_volume_mm3
        comparison = read_marker_comparison(results / "compare" / f"markers_case_{case}.json")
        w = " ".join(f"{m['w']:.3f}" for m in comparison["rmse_mm"].values())
        peaks = " ".join(f"{e:+.3f}" for e in comparison["w_peak_error_mm"].values())
        lines.append(
            f"| {case} | {job['s'] / 60:.1f} | {job['max_rss'] / 1024:.2f} "
            f"| {fe.newton_iterations} ({fe.cutbacks}) "
            f"| {fe.factorisations} | {fe.states.relative_residuals.max():.1e} "
            f"| {np.abs(wall / wall[0] - 1.0).max():.1e} "
            f"| {fe.min_node_jacobian.min():.2f} ({int(np.sum(fe.min_node_jacobian <= 0))}) "
            f"| {w} | {peaks} |"
        )
    same_bond = mesh_agreement(config, cases)
    if same_bond:
        lines += ["", same_bond]
    total = budget(rows)
    lines += [
        "",
        f"The whole run on the overlay: {total['build_wall_s'] / 60:.1f} min from the first job's "
        f"start to the last one's end, {total['cpu_s'] / 60:.1f} min of CPU over its rules.",
    ]
    return "\n".join(lines)


def mesh_agreement(config: dict, cases: dict[str, PhantomCase]) -> str:
    """The sentence comparing each case's markers with the default preset's run at the same bond
    (``benchmarks/fe_phantom.py --json`` in results/benchmarks/apex_bond/, 4-point rule, the
    config's straightening): the largest difference of a marker's displacement over the cycle,
    as a share of that marker's peak displacement. Empty if no such run is there."""
    k = config["phantom_fe"].get("apex_attachment_stiffness_kpa_per_mm")
    ratio = config["mesh"]["surface"]["min_jacobian_ratio"]
    runs = [json.loads(path.read_text()) for path in sorted(DEFAULT_RUNS.glob("*.json"))]
    parts = []
    for case, fe in cases.items():
        default = next(
            (
                r
                for r in runs
                if r["preset"] == "default"
                and r["case"] == case
                and r.get("quadrature_order", 2) == 2
                and r.get("min_jacobian_ratio") == ratio
                and r["apex_stiffness_kpa_per_mm"] == ("rigid" if k is None else k)
            ),
            None,
        )
        if default is None:
            continue
        run = fe.run
        columns = [run.marker_ids.index(i) for i in default["marker_ids"]]
        paper = run.marker_displacement_mm[:, columns]
        other = np.asarray(default["marker_displacement_mm"])
        if other.shape != paper.shape:
            continue
        difference = np.linalg.norm(paper - other, axis=2).max(axis=0)
        peak = np.linalg.norm(other, axis=2).max(axis=0)
        share = 100 * difference / peak
        parts.append(
            f"case {case}: at most {difference.max():.3f} mm, "
            f"{share.min():.2f}-{share.max():.2f} % of each marker's peak displacement"
        )
    if not parts:
        return ""
    return (
        "Against the default preset at the same bond (benchmarks/fe_phantom.py), the markers' "
        "displacements over the cycle differ by " + "; ".join(parts) + "."
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--print", action="store_true", help="print the table, leave the docs")
    args = parser.parse_args()
    publish(DOC, "phantom:paper", table(preset_config(OVERLAY)), args.print)


if __name__ == "__main__":
    main()
