"""Table of phantom cycles written by ``benchmarks/fe_phantom.py --json``: each run against the
rigid apex bond of the same preset and case on the 4-point rule (does a compliant apex bond change
the markers by more than the camera noise?).

For every run: the mesh (preset and ``min_jacobian_ratio``, the curved-element straightening), the
apex bond, the quadrature points a tetrahedron, wall time, peak memory, Newton iterations and
factorisations, the largest converged relative residual, the largest apex-face slip |u - g|, the
marker RMSE against the measured tracks (largest over markers and components) and its change from
the rigid run, the largest change of any marker's simulated displacement from the rigid run, the
smallest J at an element node over the cycle with the number of steps where an element folds (J <= 0
at a node: :func:`cardiocal.fe.post.folded_elements`; '-' for a JSON without them), the w peak
errors and the LV/RV volume change range (Zhu 2014 eq. 13). A run whose cycle did not finish has
no JSON.

    .venv/bin/python benchmarks/fe_phantom_table.py results/benchmarks/apex_bond/default_A_k*.json
    .venv/bin/python benchmarks/fe_phantom_table.py --docs   # every run in apex_bond/

``--docs`` writes three blocks of docs/phantom.md from the runs: ``phantom:folds`` (the default
preset's rigid and k = 200 runs on the 4- and 14-point rules, straightened or not),
``phantom:apex_bond`` (the default preset, the configured straightening and the 4-point rule: each
bond against the rigid one) and ``phantom:solver`` (a ``--fresh`` run against the reused
factorisations of the same cycle).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
import yaml

ROOT = Path(__file__).resolve().parents[1]
RUNS = ROOT / "results" / "benchmarks" / "apex_bond"
DOC = ROOT / "docs" / "phantom.md"

#: quadrature points a tetrahedron of the solver's rule (``--quadrature-order``)
POINTS = {2: 4, 5: 14}


def _key(run: dict) -> tuple[str, str, str]:
    """A run's mesh and case: the preset, the curved-element straightening, the case."""
    return run["preset"], _ratio(run), run["case"]


def _ratio(run: dict) -> str:
    """The mesh's ``min_jacobian_ratio`` ('-' for a given mesh or a JSON without it)."""
    ratio = run.get("min_jacobian_ratio")
    return "-" if ratio is None else f"{ratio:g}"


def _rows(runs: list[dict]) -> list[str]:
    rigid = {
        _key(run): run
        for run in runs
        if run["apex_stiffness_kpa_per_mm"] == "rigid" and run.get("quadrature_order", 2) == 2
    }
    header = (
        f"{'preset':>8} {'ratio':>5} {'case':>4} {'k kPa/mm':>9} {'points':>6} {'wall s':>7} "
        f"{'RSS GB':>6} {'Newton':>6} {'fact':>4} {'resid':>8} {'slip mm':>7} {'RMSE mm':>7} "
        f"{'dRMSE':>7} {'max|du|':>7} {'min J':>6} {'folds':>5}  w peak error mm (markers)      LV "
        "% [min, max]   RV % [min, max]"
    )
    lines = [header]
    for run in sorted(runs, key=lambda r: (_key(r), _stiffness(r))):
        rmse = max(v for components in run["rmse_mm"].values() for v in components.values())
        reference = rigid.get(_key(run))
        if reference is not None:
            d_rmse = max(
                abs(run["rmse_mm"][m][c] - reference["rmse_mm"][m][c])
                for m in run["rmse_mm"]
                for c in run["rmse_mm"][m]
            )
            du = _largest_change_mm(run, reference)
        else:
            d_rmse = du = float("nan")
        peaks = " ".join(f"{value:+.3f}" for value in run["w_peak_error_mm"].values())
        volumes = "  ".join(
            f"[{v['min']:+.2f}, {v['max']:+.2f}]" for v in run["volume_change_percent"].values()
        )
        k = run["apex_stiffness_kpa_per_mm"]
        node_j = f"{run['min_node_jacobian']:6.2f}" if "min_node_jacobian" in run else f"{'-':>6}"
        folds = f"{run['folded_steps']:5d}" if "folded_steps" in run else f"{'-':>5}"
        lines.append(
            f"{run['preset']:>8} {_ratio(run):>5} {run['case']:>4} "
            f"{k if k == 'rigid' else f'{k:g}':>9} {POINTS[run.get('quadrature_order', 2)]:6d} "
            f"{run['wall_s']:7.0f} {run['peak_rss_gb']:6.2f} {run['newton_iterations']:6d} "
            f"{run['factorisations']:4d} {run['largest_relative_residual']:8.1e} "
            f"{run.get('apex_slip_max_mm', 0.0):7.3f} {rmse:7.3f} {d_rmse:7.3f} {du:7.3f} {node_j} "
            f"{folds}  {peaks}  {volumes}"
        )
    return lines


def _stiffness(run: dict) -> float:
    """The bond's k for sorting: rigid first."""
    k = run["apex_stiffness_kpa_per_mm"]
    return 0.0 if k == "rigid" else float(k)


def _largest_change_mm(run: dict, rigid: dict) -> float:
    """The largest change of any marker's simulated u, v or w over the cycle from the rigid run."""
    return float(
        np.abs(
            np.array(run["marker_displacement_mm"]) - np.array(rigid["marker_displacement_mm"])
        ).max()
    )


def folds_block(runs: list[dict]) -> str:
    """The default preset's runs on either rule, straightened or not, rigid or at k = 200."""
    chosen = [
        r
        for r in runs
        if r["preset"] == "default"
        and r["apex_stiffness_kpa_per_mm"] in ("rigid", 200.0)
        and r.get("strategy", "reused") == "reused"
    ]
    return "```\n" + "\n".join(_rows(chosen)) + "\n```"


def apex_bond_block(runs: list[dict], ratio: float) -> str:
    """The default preset (straightened at the config's ``ratio``, 4-point rule): each bond's
    largest slip, its largest change of a marker from the rigid bond, and the LV volume change."""
    chosen = [
        r
        for r in runs
        if r["preset"] == "default"
        and r.get("quadrature_order", 2) == 2
        and r.get("min_jacobian_ratio") == ratio
        and r.get("strategy", "reused") == "reused"
    ]
    rigid = {r["case"]: r for r in chosen if r["apex_stiffness_kpa_per_mm"] == "rigid"}
    lines = [
        "| case | k (kPa/mm) | apex slip max (mm) | largest change of a marker's u, v, w (mm) "
        "| LV change max (%) | cycle wall (s) |",
        "|---|---|---|---|---|---|",
    ]
    for run in sorted(chosen, key=lambda r: (r["case"], _stiffness(r))):
        k = run["apex_stiffness_kpa_per_mm"]
        reference = rigid.get(run["case"])
        change = (
            "-"
            if k == "rigid" or reference is None
            else f"{_largest_change_mm(run, reference):.3f}"
        )
        lines.append(
            f"| {run['case']} | {k if k == 'rigid' else f'{float(k):g}'} "
            f"| {run.get('apex_slip_max_mm', 0.0):.2f} | {change} "
            f"| {run['volume_change_percent']['lv']['max']:.2f} | {run['wall_s']:.0f} |"
        )
    return "\n".join(lines)


def solver_block(runs: list[dict], ratio: float) -> str:
    """Reused against fresh factorisations on the same cycle (default preset, the config's
    straightening, 4-point rule, the same case and bond): the work, the time and how far the
    markers differ."""
    chosen = [
        r
        for r in runs
        if r["preset"] == "default"
        and r.get("quadrature_order", 2) == 2
        and r.get("min_jacobian_ratio") == ratio
    ]
    lines = [
        "| case | k (kPa/mm) | factorisations | Newton it. | GMRES it. | cycle wall (s) "
        "| markers' largest difference (mm) |",
        "|---|---|---|---|---|---|---|",
    ]
    for fresh in sorted(
        (r for r in chosen if r["strategy"] == "fresh"), key=lambda r: (r["case"], _stiffness(r))
    ):
        reused = next(
            (
                r
                for r in chosen
                if r["strategy"] == "reused"
                and r["case"] == fresh["case"]
                and r["apex_stiffness_kpa_per_mm"] == fresh["apex_stiffness_kpa_per_mm"]
            ),
            None,
        )
        if reused is None:
            continue
        k = fresh["apex_stiffness_kpa_per_mm"]
        for label, r in (("every iteration", fresh), ("reused", reused)):
            lines.append(
                f"| {r['case']} | {k if k == 'rigid' else f'{float(k):g}'} | {label}: "
                f"{r['factorisations']} | {r['newton_iterations']} | {r['gmres_iterations']} "
                f"| {r['wall_s']:.0f} | "
                + ("-" if r is fresh else f"{_largest_change_mm(r, fresh):.1e}")
                + " |"
            )
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "runs", nargs="*", type=Path, help="JSON files of benchmarks/fe_phantom.py --json"
    )
    parser.add_argument(
        "--docs",
        action="store_true",
        help="write the blocks of docs/phantom.md (default runs: every JSON in apex_bond/)",
    )
    args = parser.parse_args()
    paths = args.runs or sorted(RUNS.glob("*.json"))
    if not paths:
        raise SystemExit(f"{RUNS}: no runs of benchmarks/fe_phantom.py --json")
    runs = [json.loads(path.read_text()) for path in paths]
    print("\n".join(_rows(runs)))
    if args.docs:
        from doc_blocks import write_block

        config = yaml.safe_load((ROOT / "config" / "config.yaml").read_text())
        ratio = config["mesh"]["surface"]["min_jacobian_ratio"]
        write_block(DOC, "phantom:folds", folds_block(runs))
        write_block(DOC, "phantom:apex_bond", apex_bond_block(runs, ratio))
        write_block(DOC, "phantom:solver", solver_block(runs, ratio))


if __name__ == "__main__":
    main()
