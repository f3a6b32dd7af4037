"""Confusion table of the 0D discrepancy stage on hidden effects written independently of it (issue 21).

Run: ``nice -n 10 .venv/bin/python benchmarks/discrepancy_cavity0d_confusion.py [--jobs 2]``
Each seed (default: the evaluation seeds 9500-9539 of :mod:`cardiocal.synth.cavity_effects`, 8 a
kind: none, the three candidates' physics in forms of the generator's own, the late atrial kick
that no candidate has) writes the PV recording of another ventricle with its effect, integrated by
the independent event-driven code, and the oracle (tests/discrepancy/hidden_cavity0d.py) runs it as
a user would: read, calibrated with the config's ``cavity0d.calibration``, analysed with the
config's ``discrepancy_cavity0d``, the verdict checked against the right answer. Prints one line a
case, the table (hidden kind x cause) and the shares of right answers against the issue's targets;
writes ``results/benchmarks/confusion_cavity0d.json`` (benchmarks/confusion_tables.py renders it
into docs/discrepancy.md). Use the development seeds (0-99, ``--first-seed 0 --last-seed 9``)
while tuning the stage.
"""

from __future__ import annotations

import argparse
import importlib.util
import os
import sys
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[1]


def oracle():
    spec = importlib.util.spec_from_file_location(
        "hidden_cavity0d", ROOT / "tests" / "discrepancy" / "hidden_cavity0d.py"
    )
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def run_seed(seed: int) -> dict:
    config = yaml.safe_load((ROOT / "config" / "config.yaml").read_text())
    with tempfile.TemporaryDirectory() as folder:
        row, _ = oracle().run_case(seed, config, Path(folder))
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
        help="cases run in parallel (one BLAS thread each); 2 only on an otherwise idle machine",
    )
    parser.add_argument(
        "--output", type=Path, default=ROOT / "results" / "benchmarks" / "confusion_cavity0d.json"
    )
    args = parser.parse_args()
    for variable in ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS"):
        os.environ[variable] = "1"

    from cardiocal.io import Meta, write_json

    hidden = oracle()
    seeds = list(range(args.first_seed, args.last_seed + 1))
    config = yaml.safe_load((ROOT / "config" / "config.yaml").read_text())
    start = time.perf_counter()
    rows: list[dict] = []

    def write(done: bool) -> None:
        """The JSON of the cases so far (rewritten after each, so a stopped run keeps its prefix)."""
        params = {
            "cavity0d": config["cavity0d"],
            "discrepancy_cavity0d": config["discrepancy_cavity0d"],
            "seeds": [row["seed"] for row in rows],
            "complete": done,
        }
        document = {
            "confusion": hidden.confusion(rows),
            "scores": hidden.scores(rows),
            "cases": rows,
            "wall_s": time.perf_counter() - start,
            "jobs": args.jobs,
        }
        write_json(args.output, document, Meta(params=params))

    with ProcessPoolExecutor(max_workers=args.jobs) as pool:
        for row in pool.map(run_seed, seeds):
            rows.append(row)
            print(hidden.format_row(row), flush=True)
            write(False)
    for kind, counts in hidden.confusion(rows).items():
        print(f"{kind}: " + ", ".join(f"{cause} {n}" for cause, n in sorted(counts.items())))
    scores = hidden.scores(rows)
    for name, score in scores.items():
        share = "-" if score["share"] is None else f"{100 * score['share']:.0f} %"
        print(
            f"{name}: {score['right']}/{score['cases']} right ({share}, target {100 * score['target']:.0f} %)"
        )
    print(
        f"{len(rows)} cases, {time.perf_counter() - start:.0f} s wall with {args.jobs} job(s) of one thread"
    )
    write(True)
    sys.exit(0 if all(score["met"] for score in scores.values() if score["cases"]) else 1)


if __name__ == "__main__":
    main()
