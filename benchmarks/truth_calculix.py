"""The phantom truth by a second code: CalculiX on the same exact shape.

Run (CalculiX from Debian: ``apt-get install calculix-ccx``):

    .venv/bin/python benchmarks/truth_calculix.py [--times 0.2 0.4] [--cases A B] [--jobs 2]

The shipped marker positions (``data/truth/truth_run/case_X_positions.csv``) are this project's
solver on the exact shape at ``truth_run.element_size_mm``: mixed P2/P1 elements, exact
incompressibility, the base spring and the apex glue as consistent face matrices. This solves the
same mesh, material, drive and springs with CalculiX
(:func:`cardiocal.verification.calculix.run_calculix_states`): displacement-only C3D10 elements with
a bulk modulus of 1000 mu, the springs lumped to the nodes (SPRING1 to ground at the base, SPRING2
to driven anchor nodes at the apex), one step a time point, each from the previous state (a
hyperelastic, quasi-static body: the state at a time does not depend on the path). It compares the
displacement of markers 1-4 at those times, in mm and in % of each marker's peak |u| over the cycle
(Zhu 2014 compared their FE with ABAQUS). Writes ``results/benchmarks/truth_calculix.json``.
"""

from __future__ import annotations

import argparse
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def calculix_case(case: str, times: list[float], increments: int, threads: int) -> dict:
    """One case: CalculiX on the truth mesh at ``times``, markers 1-4 against the shipped
    positions."""
    import numpy as np
    import yaml

    from cardiocal.fe import NeoHookean, Options
    from cardiocal.fe.post import interpolate_p2, locate
    from cardiocal.fe.solver import Problem
    from cardiocal.phantom.drive import BaseSupport
    from cardiocal.phantom.simulate import cycle_conditions
    from cardiocal.synth.truth_run import (
        read_positions_csv,
        truth_marker_references,
        truth_mesh,
        truth_motion_table,
    )
    from cardiocal.verification.calculix import run_calculix_states

    truth = yaml.safe_load((ROOT / "data" / "truth" / "truth.yaml").read_text())
    settings = truth["truth_run"]
    mu = float(settings["shear_modulus_kpa"])
    mesh, _ = truth_mesh(truth, float(settings["element_size_mm"]))
    references = truth_marker_references(mesh, truth)
    markers = sorted(references)
    motion = truth_motion_table(truth, case)
    problem = Problem(
        mesh,
        NeoHookean(mu),
        cycle_conditions(
            BaseSupport(float(settings["base_stiffness_kpa_per_mm"])),
            motion,
            settings.get("apex_stiffness_kpa_per_mm"),
        ),
        Options(progress=False),
    )
    states = run_calculix_states(problem, times, mu, increments=increments, threads=threads)
    at_markers, _ = interpolate_p2(
        problem.space,
        states.displacement_mm,
        locate(problem, np.array([references[m] for m in markers]).T),
        gradient=False,
    )
    frames, shipped = read_positions_csv(
        ROOT / "data" / "truth" / "truth_run" / f"case_{case}_positions.csv"
    )
    at = [int(np.argmin(np.abs(frames - t))) for t in times]
    if np.abs(frames[at] - times).max() > 1e-6:
        raise SystemExit(f"case {case}: the camera frames do not include the times {times} s")
    rows = {}
    for row, marker in enumerate(markers):
        ours = shipped[marker] - shipped[marker][0]
        peak = float(np.max(np.linalg.norm(ours, axis=1)))
        difference = at_markers[:, row] - ours[at]
        rows[f"marker{marker}"] = {
            "peak_displacement_mm": peak,
            "difference_mm": difference.tolist(),
            "max_difference_mm": float(np.abs(difference).max()),
            "max_percent_of_peak": float(100 * np.abs(difference).max() / peak),
            "w_cardiocal_mm": ours[at, 2].tolist(),
            "w_calculix_mm": at_markers[:, row, 2].tolist(),
        }
    return {"tetrahedra": int(mesh.t.shape[1]), "calculix_wall_s": states.wall_s, "markers": rows}


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument(
        "--times",
        type=float,
        nargs="+",
        default=[0.2, 0.4],
        help="time points of the cycle compared (s)",
    )
    parser.add_argument("--cases", nargs="+", default=["A", "B"])
    parser.add_argument(
        "--increments",
        type=int,
        default=4,
        help="CalculiX's first and largest increment: 1/this of a step (automatic below it)",
    )
    parser.add_argument("--jobs", type=int, default=2, help="cases solved at once")
    parser.add_argument(
        "--threads", type=int, default=1, help="CalculiX's equation-solver threads a case"
    )
    parser.add_argument(
        "--output", type=Path, default=ROOT / "results" / "benchmarks" / "truth_calculix.json"
    )
    args = parser.parse_args()

    import yaml

    from cardiocal.io import Meta, write_json

    truth = yaml.safe_load((ROOT / "data" / "truth" / "truth.yaml").read_text())
    with ProcessPoolExecutor(max_workers=args.jobs) as pool:
        cases = dict(
            zip(
                args.cases,
                pool.map(
                    calculix_case,
                    args.cases,
                    *zip(
                        *[(args.times, args.increments, args.threads)] * len(args.cases),
                        strict=True,
                    ),
                ),
                strict=True,
            )
        )
    report = {
        "element_size_mm": float(truth["truth_run"]["element_size_mm"]),
        "times_s": args.times,
        "bulk_modulus_over_mu": 1000.0,
        "cases": cases,
    }
    for case, result in cases.items():
        print(
            f"case {case}: {result['tetrahedra']} tetrahedra, CalculiX "
            f"{result['calculix_wall_s']:.0f} s"
        )
        for name, entry in result["markers"].items():
            ws = ", ".join(
                f"{a:+.3f}/{b:+.3f}"
                for a, b in zip(entry["w_cardiocal_mm"], entry["w_calculix_mm"], strict=True)
            )
            print(
                f"  {name}: largest difference {entry['max_difference_mm']:.3f} mm = "
                f"{entry['max_percent_of_peak']:.2f} % of its peak |u| "
                f"{entry['peak_displacement_mm']:.2f} mm; w cardiocal/CalculiX at {args.times} s: "
                f"{ws}"
            )
    report["largest_percent_of_peak"] = max(
        e["max_percent_of_peak"] for r in cases.values() for e in r["markers"].values()
    )
    print(
        "largest difference of any marker, % of its peak |u|: "
        f"{report['largest_percent_of_peak']:.2f}"
    )
    inputs = (ROOT / "data" / "truth" / "truth.yaml",) + tuple(
        ROOT / "data" / "truth" / "truth_run" / f"case_{case}_positions.csv" for case in args.cases
    )
    write_json(
        args.output,
        report,
        Meta(params=vars(args) | {"output": str(args.output)}, inputs=tuple(map(str, inputs))),
    )
    print(f"wrote {args.output}")


if __name__ == "__main__":
    main()
