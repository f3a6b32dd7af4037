"""Benchmark: the phantom discrepancy on the FE model itself against the sweep's surrogate.

On the shipped data (the workflow's mesh ``results/mesh/phantom.h5`` and fitted apex motions
``results/motion/case_<X>.h5``: run ``make run`` first), with the config's ``discrepancy_phantom``
settings, the stage's method runs twice:

* ``fe``: Gauss-Newton on the FE model (:func:`cardiocal.discrepancy.phantom_fe.analyse_on_fe`):
  runs with exact tangent-linear slopes at the accepted estimates, cubic Hermite between them;
* ``sweep``: the Paramspace sweep of ``config/sweeps/phantom.tsv``, every value one FE run a case,
  PCHIP between them.

For every fitted FE candidate it prints both estimates with their standard errors, their
difference in standard errors, and the surrogate's own error at the FE estimate theta: the RMS
over cases, markers, components and steps of PCHIP(theta) - FE(theta) (the FE model's run at
theta, or its Hermite interpolant within ``fe_runs.tolerance_se`` of one), in the markers' noise
SDs (their median). It prints the verdicts and
causes, the runs and FE seconds of each, and writes
``results/benchmarks/discrepancy_phantom_fe.json``.

    .venv/bin/python benchmarks/discrepancy_phantom_fe.py
"""

from __future__ import annotations

import argparse
import logging
import os
import time
from pathlib import Path

import numpy as np
import pandas as pd
import yaml

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument(
        "--output",
        type=Path,
        default=ROOT / "results" / "benchmarks" / "discrepancy_phantom_fe.json",
    )
    parser.add_argument(
        "--docs", action="store_true", help="write the table into docs/discrepancy.md"
    )
    args = parser.parse_args()
    for variable in ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS"):
        os.environ[variable] = "1"
    logging.basicConfig(level=logging.INFO, format="%(message)s")

    from cardiocal.discrepancy.phantom import (
        PhantomProblem,
        analysis_settings,
        measured_for_case,
        phantom_candidates,
        sweep_case,
    )
    from cardiocal.discrepancy.phantom_fe import CaseModel, RefineSettings, analyse_on_fe, fe_runs
    from cardiocal.discrepancy.selection import analyse
    from cardiocal.io import Meta, write_json
    from cardiocal.mesh import load_phantom_mesh
    from cardiocal.motion import RobustSplineSettings, read_apex_motion
    from cardiocal.phantom.marker_store import screen_raw_markers
    from cardiocal.phantom.stage import PhantomSettings

    config = yaml.safe_load((ROOT / "config" / "config.yaml").read_text())
    section = config["discrepancy_phantom"]
    mesh, _ = load_phantom_mesh(ROOT / "results" / "mesh" / "phantom.h5")
    fe = PhantomSettings.from_params(config["phantom_fe"], config["motion"]["apex_marker"])
    step_s = float(section["time_step_s"])
    settings = analysis_settings(section)
    candidates = phantom_candidates(section["candidates"])
    cameras = ROOT / "data" / "raw" / config["motion"]["cameras"]
    cases = sorted(config["cases"])
    inputs, measured = {}, {}
    for case in cases:
        screened = screen_raw_markers(
            ROOT / "data" / "raw" / config["cases"][case]["markers"],
            cameras,
            config["phantom_fe"]["markers"],
            RobustSplineSettings.from_config(config["motion"]["spline"]),
        )
        references, measured[case] = measured_for_case(mesh, screened, fe)
        inputs[case] = (
            read_apex_motion(ROOT / "results" / "motion" / f"case_{case}.h5"),
            references,
        )

    start = time.perf_counter()
    bond = fe.apex_attachment_stiffness_kpa_per_mm
    models = {
        case: CaseModel(
            mesh,
            motion,
            references,
            fe.shear_modulus_kpa,
            step_s,
            fe.options,
            apex_stiffness_kpa_per_mm=bond,
        )
        for case, (motion, references) in inputs.items()
    }
    on_fe, fe_problem = analyse_on_fe(
        models, measured, candidates, settings, RefineSettings.from_config(section["fe_runs"])
    )
    fe_wall_s = time.perf_counter() - start

    table = pd.read_csv(ROOT / section["sweep"], sep="\t")
    grid = {
        name: [float(v) for v in table.value[table.candidate == name]]
        for name in ("base_compliance", "material_stiffening")
    }
    start = time.perf_counter()
    swept = {
        case: sweep_case(
            mesh, motion, references, grid, fe.shear_modulus_kpa, step_s, fe.options, bond
        )
        for case, (motion, references) in inputs.items()
    }
    sweep_problem = PhantomProblem(swept, measured, candidates)
    on_sweep = analyse(sweep_problem, settings)
    sweep_wall_s = time.perf_counter() - start

    noise_mm = float(np.median(list(fe_problem.noise_sd.values())))
    report = {
        "fe": summary(on_fe, fe_wall_s),
        "sweep": summary(on_sweep, sweep_wall_s),
        "fe_runs": fe_runs(models),
        "sweep_grid": grid,
        "noise_sd_mm": noise_mm,
        "candidates": {},
    }
    for name, fitted in report["fe"]["estimates"].items():
        if (
            name not in fe_problem.trajectories[cases[0]].values
            or name not in report["sweep"]["estimates"]
        ):
            continue
        value = fitted["value"]
        other = report["sweep"]["estimates"][name]
        error = np.concatenate(
            [
                (
                    swept[case].at(name, value) - fe_problem.trajectories[case].at(name, value)
                ).ravel()
                for case in cases
            ]
        )
        on_run = bool(
            np.min(np.abs(fe_problem.trajectories[cases[0]].values[name] - value))
            <= 1e-9 * max(abs(value), 1.0)
        )
        report["candidates"][name] = {
            "fe": fitted,
            "sweep": other,
            "difference_se": (other["value"] - value) / fitted["standard_error"],
            "surrogate_rms_error_noise_sds": float(np.sqrt(np.mean(error**2)) / noise_mm),
            "fe_estimate_on_a_run": on_run,
        }
    for method in ("fe", "sweep"):
        print(
            f"{method:6s}: {report[method]['verdict']} ({report[method]['cause']}), "
            f"{report[method]['wall_s']:.0f} s"
        )
    for name, row in report["candidates"].items():
        fe_, sw = row["fe"], row["sweep"]
        print(
            f"{name:20s} FE {fe_['value']:.4g} +- {fe_['standard_error']:.2g}  sweep "
            f"{sw['value']:.4g} +- {sw['standard_error']:.2g}  ({row['difference_se']:+.1f} SE; "
            f"the surrogate errs by {row['surrogate_rms_error_noise_sds']:.2f} noise SDs RMS at "
            f"the FE estimate{'' if row['fe_estimate_on_a_run'] else ', between runs'})"
        )
    print(f"FE runs: {report['fe_runs']['values']}; sweep grid: {grid}")
    write_json(args.output, report, Meta(params={"config": "config/config.yaml"}))
    table = markdown(report)
    print(table)
    if args.docs:
        from doc_blocks import write_block

        write_block(ROOT / "docs" / "discrepancy.md", "discrepancy:phantom_fe", table)


def markdown(report: dict) -> str:
    """The docs table: each fitted FE candidate's estimate on the FE model and on the sweep."""
    from cardiocal.units import unit_suffix

    lines = [
        (
            "| candidate | on the FE model (runs) | on the sweep (its values) | sweep - FE | the "
            "sweep's error at the FE estimate |"
        ),
        "|---|---|---|---|---|",
    ]
    for name, row in report["candidates"].items():
        fe, sweep = row["fe"], row["sweep"]
        runs = ", ".join(f"{v:.4g}" for v in report["fe_runs"]["values"][name])
        grid = ", ".join(f"{v:g}" for v in [0.0] + report["sweep_grid"][name])
        lines.append(
            f"| `{name}` | {fe['value']:.4g} +- "
            f"{fe['standard_error']:.2g}{unit_suffix(fe['units'])} ({runs}) "
            f"| {sweep['value']:.4g} +- {sweep['standard_error']:.2g} ({grid}) | "
            f"{row['difference_se']:+.1f} SE | {row['surrogate_rms_error_noise_sds']:.2f} noise "
            "SDs RMS |"
        )
    fe, sweep = report["fe"], report["sweep"]
    lines.append("")
    lines.append(
        f"Shipped data, `config/config.yaml`: verdict on the FE model {fe['verdict']} "
        f"({fe['cause']}), on the sweep {sweep['verdict']} ({sweep['cause']}); {fe['wall_s']:.0f} "
        f"s against {sweep['wall_s']:.0f} s in one process (FE runs and the method; the median "
        f"marker noise SD {report['noise_sd_mm']:.3f} mm)."
    )
    return "\n".join(lines)


def summary(analysis, wall_s: float) -> dict:
    """Verdict, cause, wall time and every fitted candidate's estimate of one analysis."""
    estimates = {
        entry["name"]: entry["parameters"][0]
        for entry in analysis.ranking
        if entry.get("fitted") and entry.get("parameters")
    }
    return {
        "verdict": analysis.verdict,
        "cause": analysis.cause,
        "wall_s": wall_s,
        "estimates": estimates,
    }


if __name__ == "__main__":
    main()
