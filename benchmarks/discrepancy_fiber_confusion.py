"""Confusion tables of the fibre discrepancy stage on hidden effects written independently of it.

Run: ``nice -n 10 .venv/bin/python benchmarks/discrepancy_fiber_confusion.py [--jobs 2]``
Each seed (default: the evaluation seeds 9300-9363 of :mod:`cardiocal.synth.papillary_effects`,
8 a kind: none, the four candidates' physics in forms of the generator's own, three effects that
are not candidates) writes the twitches of another muscle with its effect, and the oracle
(tests/discrepancy/hidden_fiber.py) runs them as a user would: read, calibrated from the config's
``fiber`` section, analysed with the config's ``discrepancy_fiber`` settings, the verdict checked
against the right answer. Prints one line a case (kind, truth, verdict, cause, parameter, the
baseline's held-out RMS in noise SDs, for a hidden effect answered `none` the
baseline's misfit on the noise-free recording, wall time), the tables (hidden kind x cause, hidden
kind x verdict) and the shares of right answers against the targets; writes
``results/benchmarks/confusion_fiber.json``. The same cases are the slow test
``tests/discrepancy/test_fiber_hidden.py::test_confusion_on_evaluation_seeds``. Use the
development seeds (0-99, ``--first-seed 0 --last-seed 7``) while tuning the stage.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from functools import partial
from pathlib import Path

import yaml
from confusion_run import load_oracle, one_blas_thread_per_process, print_scores, run_cases

ROOT = Path(__file__).resolve().parents[1]


def run_seed(seed: int, signal_name: str) -> dict:
    from cardiocal.synth import papillary_effects

    truth = yaml.safe_load((ROOT / "data" / "truth" / "truth.yaml").read_text())
    config = yaml.safe_load((ROOT / "config" / "config.yaml").read_text())
    signal = {"full": papillary_effects.FULL_SIGNAL, "short": papillary_effects.SHORT_SIGNAL}[
        signal_name
    ]
    with tempfile.TemporaryDirectory() as folder:
        return load_oracle("hidden_fiber").run_case(
            seed, truth["papillary"], config, Path(folder), signal
        )


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--first-seed", type=int, default=9300)
    parser.add_argument("--last-seed", type=int, default=9363)
    parser.add_argument(
        "--signal",
        choices=("full", "short"),
        default="full",
        help="the shipped protocol, or three afterloads and 0.4 s",
    )
    parser.add_argument(
        "--jobs",
        type=int,
        default=1,
        help="cases run in parallel (one BLAS thread each); 2 only with nothing else running",
    )
    parser.add_argument(
        "--output", type=Path, default=ROOT / "results" / "benchmarks" / "confusion_fiber.json"
    )
    args = parser.parse_args()
    one_blas_thread_per_process()
    hidden = load_oracle("hidden_fiber")
    config = yaml.safe_load((ROOT / "config" / "config.yaml").read_text())
    params = {
        "fiber": config["fiber"],
        "discrepancy_fiber": config["discrepancy_fiber"],
        "signal": args.signal,
    }
    seeds = range(args.first_seed, args.last_seed + 1)
    rows, wall = run_cases(
        partial(run_seed, signal_name=args.signal), seeds, hidden, params, args.output, args.jobs
    )
    print(hidden.format_confusion(hidden.confusion(rows)))
    sys.exit(print_scores(hidden, rows, wall, args.jobs))


if __name__ == "__main__":
    main()
