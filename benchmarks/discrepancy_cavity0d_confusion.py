"""Confusion table of the 0D discrepancy stage on hidden effects written independently of it.

Run: ``nice -n 10 .venv/bin/python benchmarks/discrepancy_cavity0d_confusion.py [--jobs 2]``
Each seed (default: the evaluation seeds 9500-9539 of :mod:`cardiocal.synth.cavity_effects`, 8 a
kind: none, the three candidates' physics in forms of the generator's own, the late atrial kick
that no candidate has) writes the PV recording of another ventricle with its effect, integrated by
the independent event-driven code, and the oracle (tests/discrepancy/hidden_cavity0d.py) runs it as
a user would: read, calibrated with the config's ``cavity0d.calibration``, analysed with the
config's ``discrepancy_cavity0d``, the verdict checked against the right answer. Prints one line a
case, the table (hidden kind x cause) and the shares of right answers against the targets;
writes ``results/benchmarks/confusion_cavity0d.json`` (benchmarks/confusion_tables.py renders it
into docs/discrepancy.md). Use the development seeds (0-99, ``--first-seed 0 --last-seed 9``)
while tuning the stage.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

import yaml
from confusion_run import load_oracle, one_blas_thread_per_process, print_scores, run_cases

ROOT = Path(__file__).resolve().parents[1]


def run_seed(seed: int) -> dict:
    config = yaml.safe_load((ROOT / "config" / "config.yaml").read_text())
    with tempfile.TemporaryDirectory() as folder:
        row, _ = load_oracle("hidden_cavity0d").run_case(seed, config, Path(folder))
    return row


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--first-seed", type=int, default=9500)
    parser.add_argument("--last-seed", type=int, default=9539)
    parser.add_argument(
        "--jobs",
        type=int,
        default=1,
        help="cases run in parallel (one BLAS thread each); 2 only with nothing else running",
    )
    parser.add_argument(
        "--output", type=Path, default=ROOT / "results" / "benchmarks" / "confusion_cavity0d.json"
    )
    args = parser.parse_args()
    one_blas_thread_per_process()
    hidden = load_oracle("hidden_cavity0d")
    config = yaml.safe_load((ROOT / "config" / "config.yaml").read_text())
    params = {
        "cavity0d": config["cavity0d"],
        "discrepancy_cavity0d": config["discrepancy_cavity0d"],
    }
    seeds = range(args.first_seed, args.last_seed + 1)
    rows, wall = run_cases(run_seed, seeds, hidden, params, args.output, args.jobs)
    for kind, counts in hidden.confusion(rows).items():
        print(f"{kind}: " + ", ".join(f"{cause} {n}" for cause, n in sorted(counts.items())))
    sys.exit(print_scores(hidden, rows, wall, args.jobs))


if __name__ == "__main__":
    main()
