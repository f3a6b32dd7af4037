r"""Is the shipped truth run converged in its mesh?

Run::

    env -u OPENBLAS_CORETYPE -u OPENBLAS_L2_SIZE \
        .venv/bin/python benchmarks/truth_run_convergence.py --coarse-mm 5.0 --jobs 2

The committed marker positions (``data/truth/truth_run/case_X_positions.csv``) come from the truth
physics on the exact shape at ``truth_run.element_size_mm``. This reruns the same physics, drive,
time steps and marker placement on the exact shape at ``--coarse-mm`` and compares, per case,
marker and component, the motion at the camera frames (rest positions removed): the largest
difference over the cycle in % of that component's peak (Zhu 2014's 2 % grid-independence
criterion), in % of the marker's peak displacement magnitude, and the RMS difference in camera
noise SDs (what the discrepancy stage would see). Writes
``results/benchmarks/truth_run_convergence.json``.
"""

from __future__ import annotations

import argparse
import os
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def coarse_case(case: str, coarse_mm: float) -> dict:
    """Marker positions (mm) at the camera frames of one case on the coarser exact-shape mesh."""
    import yaml

    from cardiocal.fe import Options
    from cardiocal.synth.truth_run import run_truth_case, truth_mesh

    truth = yaml.safe_load((ROOT / "data" / "truth" / "truth.yaml").read_text())
    start = time.process_time()
    mesh, _ = truth_mesh(truth, coarse_mm)
    frames, positions = run_truth_case(mesh, truth, case, Options(progress=False))
    return {
        "frames": frames,
        "positions": positions,
        "tetrahedra": int(mesh.t.shape[1]),
        "cpu_s": time.process_time() - start,
    }


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument(
        "--coarse-mm", type=float, default=5.0, help="element size of the coarser exact-shape mesh"
    )
    parser.add_argument("--jobs", type=int, default=1, help="cases run at once (one thread each)")
    parser.add_argument(
        "--output",
        type=Path,
        default=ROOT / "results" / "benchmarks" / "truth_run_convergence.json",
    )
    args = parser.parse_args()
    for variable in ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS"):
        os.environ[variable] = "1"

    import numpy as np
    import yaml

    from cardiocal.io import Meta, write_json
    from cardiocal.synth.truth_run import read_positions_csv

    truth = yaml.safe_load((ROOT / "data" / "truth" / "truth.yaml").read_text())
    settings = truth["truth_run"]
    noise_mm = float(truth["cameras"]["pixel_noise_px"]) * float(
        truth["cameras"]["rig"][settings["markers"]["camera"]]["scale_mm_per_px"]
    )
    cases = sorted(truth["apex_motion"]["cases"])
    with ProcessPoolExecutor(max_workers=args.jobs) as pool:
        runs = dict(
            zip(cases, pool.map(coarse_case, cases, [args.coarse_mm] * len(cases)), strict=True)
        )
    report = {
        "fine_mm": float(settings["element_size_mm"]),
        "coarse_mm": args.coarse_mm,
        "noise_sd_mm": noise_mm,
        "apex_stiffness_kpa_per_mm": settings.get("apex_stiffness_kpa_per_mm"),
        "cases": {},
    }
    print(
        f"shipped truth ({settings['element_size_mm']} mm) against {args.coarse_mm} mm: largest "
        "difference over the cycle, % of the component's peak / % of the marker's peak |u| / RMS "
        "in noise SDs"
    )
    worst = 0.0
    for case in cases:
        frames, shipped = read_positions_csv(
            ROOT / "data" / "truth" / "truth_run" / f"case_{case}_positions.csv"
        )
        coarse = runs[case]
        rows = {}
        for marker in sorted(shipped):
            fine_u = shipped[marker] - shipped[marker][0]
            coarse_u = coarse["positions"][marker] - coarse["positions"][marker][0]
            magnitude_peak = float(np.max(np.linalg.norm(fine_u, axis=1)))
            for component, axis in (("u", 0), ("v", 1), ("w", 2)):
                difference = np.abs(coarse_u[:, axis] - fine_u[:, axis])
                rows[f"marker{marker} {component}"] = {
                    "max_percent_of_peak": float(
                        100 * difference.max() / np.max(np.abs(fine_u[:, axis]))
                    ),
                    "max_percent_of_magnitude_peak": float(100 * difference.max() / magnitude_peak),
                    "rms_noise_sds": float(np.sqrt(np.mean(difference**2)) / noise_mm),
                }
                worst = max(
                    worst, rows[f"marker{marker} {component}"]["max_percent_of_magnitude_peak"]
                )
        report["cases"][case] = {
            "tetrahedra_coarse": coarse["tetrahedra"],
            "cpu_s_coarse": coarse["cpu_s"],
            "markers": rows,
        }
        print(f"case {case} ({coarse['tetrahedra']} tets coarse, {coarse['cpu_s']:.0f} CPU s)")
        for key, row in rows.items():
            print(
                f"  {key}: {row['max_percent_of_peak']:6.2f} % / "
                f"{row['max_percent_of_magnitude_peak']:5.2f} % / {row['rms_noise_sds']:.2f} SD"
            )
    report["largest_percent_of_magnitude_peak"] = worst
    print(
        f"largest difference of any marker component, % of that marker's peak |u|: {worst:.2f} "
        "(criterion 2 %)"
    )
    write_json(args.output, report, Meta(params={"coarse_mm": args.coarse_mm, "jobs": args.jobs}))
    print(f"wrote {args.output}")


if __name__ == "__main__":
    main()
