"""Confusion matrix of the fibre discrepancy stage over seeded hidden effects (issue 9).

Run: ``OPENBLAS_CORETYPE= OPENBLAS_L2_SIZE= nice -n 5 .venv/bin/python benchmarks/discrepancy_fiber_confusion.py --jobs 2``
Each seed (default 2-21: four cases of every kind, "none" included) writes the twitches of the
truth's base law plus the hidden effect of :func:`cardiocal.synth.papillary_effects.draw`, runs the
stage's analysis with the shipped ``discrepancy_fiber`` settings and checks what issue 9 asks
(:func:`~cardiocal.synth.papillary_effects.check_hidden_case`). Prints one line a case, the matrix
(hidden x named) and the wall time, and writes ``results/benchmarks/confusion_fiber.json``. The
same cases are the slow test ``tests/discrepancy/test_fiber_family.py::test_confusion_matrix_over_20_seeds``.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import sys
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[1]


def run_seed(seed: int) -> dict:
    from cardiocal.discrepancy.fiber import FiberDiscrepancySettings
    from cardiocal.synth.papillary_effects import run_hidden_case

    truth = yaml.safe_load((ROOT / "data" / "truth" / "truth.yaml").read_text())
    config = yaml.safe_load((ROOT / "config" / "config.yaml").read_text())
    settings = FiberDiscrepancySettings.from_config(config["discrepancy_fiber"], "config/config.yaml")
    start = time.perf_counter()
    with tempfile.TemporaryDirectory() as folder:
        row = run_hidden_case(truth["papillary"], settings, Path(folder), seed)
    row["wall_s"] = time.perf_counter() - start
    return row


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--first-seed", type=int, default=2)
    parser.add_argument("--last-seed", type=int, default=21)
    parser.add_argument("--jobs", type=int, default=1, help="cases run in parallel (one BLAS thread each)")
    parser.add_argument("--output", type=Path, default=ROOT / "results" / "benchmarks" / "confusion_fiber.json")
    args = parser.parse_args()
    for variable in ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS"):
        os.environ[variable] = "1"

    from cardiocal.discrepancy.fiber import FiberDiscrepancySettings
    from cardiocal.io import Meta, write_json
    from cardiocal.discrepancy.confusion import confusion_matrix, format_case, format_confusion
    from cardiocal.synth.papillary_effects import LABELS, TEST_SIGNAL

    seeds = list(range(args.first_seed, args.last_seed + 1))
    start = time.perf_counter()
    rows = []
    with ProcessPoolExecutor(max_workers=args.jobs) as pool:
        for row in pool.map(run_seed, seeds):
            rows.append(row)
            print(f"{format_case(row)}  ({row['wall_s']:.0f} s)", flush=True)
    wall = time.perf_counter() - start
    matrix = confusion_matrix(rows, LABELS)
    print(format_confusion(matrix))
    failed = [row["seed"] for row in rows if row["failures"]]
    print(f"{len(rows)} cases, {len(failed)} failing {failed}; {wall:.0f} s wall with {args.jobs} job(s) (load average {os.getloadavg()[0]:.1f})")
    config = yaml.safe_load((ROOT / "config" / "config.yaml").read_text())
    settings = FiberDiscrepancySettings.from_config(config["discrepancy_fiber"], "config/config.yaml")
    params = {"discrepancy_fiber": dataclasses.asdict(settings), "signal": TEST_SIGNAL, "seeds": seeds}
    write_json(args.output, {"confusion": matrix, "cases": rows, "wall_s": wall, "jobs": args.jobs, "load_average": os.getloadavg()}, Meta(params=params))
    sys.exit(1 if failed else 0)


if __name__ == "__main__":
    main()
