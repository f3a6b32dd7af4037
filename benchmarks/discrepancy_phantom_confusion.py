r"""Confusion table of the phantom discrepancy stage on hidden effects written independently.

Run::

    env -u OPENBLAS_CORETYPE -u OPENBLAS_L2_SIZE \
        .venv/bin/python benchmarks/discrepancy_phantom_confusion.py

Runs the slow test ``tests/phantom/test_discrepancy_phantom.py::test_hidden_effect_evaluation_seed``
(evaluation seeds 8000-8055 by default, 8 of each kind: none, the four candidates, a rolled marker
camera and a slipping bead; ``--seeds`` picks some) through pytest, so the cases are the test's:
the generator :mod:`cardiocal.synth.phantom_effects` (truth on the 6 mm tube and the tube on a pad,
0.05 s steps), the stage on the 8 mm tube with all four candidates, and the oracle's right answer
(tests/phantom/hidden_phantom.py). One thread (OMP/MKL/OpenBLAS) a job; ``--jobs 2`` runs two
pytest processes, the seeds dealt round-robin. The script prints one line a case (seed, kind, truth,
effect size, verdict and cause, recovered value +- se, baseline and remaining held-out RMS in noise
SDs, wall time; the effect's RMS and the misfit test's power to detect it), the table (hidden kind x
answer: ``none``, a candidate, ``unexplained``; partial answers counted apart) with the share
answered right per kind (verdict and cause; a named parameter off the hidden magnitude counted
apart), and writes ``results/benchmarks/confusion_phantom.json`` (docs tables:
benchmarks/confusion_tables.py). Exit status 1 if a case fails.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
TEST = "tests/phantom/test_discrepancy_phantom.py::test_hidden_effect_evaluation_seed"
ANSWERS = (
    "none",
    "base_compliance",
    "material_stiffening",
    "marker_time_offset",
    "camera_scale",
    "unexplained",
)


class CaseRows:
    """pytest plugin: the ``case`` row each test recorded, or an error row for a case that raised
    before recording one (``error_fields(seed)``: what the error row holds besides the seed)."""

    def __init__(self, format_row, error_fields=lambda seed: {}):
        self.rows: list[dict] = []
        self.format_row = format_row
        self.error_fields = error_fields

    def pytest_runtest_logreport(self, report):
        if report.when != "call":
            if report.failed:  # set-up or tear-down error
                self.rows.append(self._error_row(report))
            return
        recorded = dict(report.user_properties)
        self.rows.append(recorded["case"] if "case" in recorded else self._error_row(report))
        row = self.rows[-1]
        if not row.get("error"):  # a recorded case (an error row printed its own line)
            print("\n" + self.format_row(row), flush=True)

    def _error_row(self, report) -> dict:
        seed = int(report.nodeid.rsplit("[", 1)[1].rstrip("]"))
        last = report.longreprtext.strip().splitlines()[-1] if report.longreprtext else "error"
        print(f"\nseed {seed}: error {last}", flush=True)
        return {
            "seed": seed,
            "error": True,
            **self.error_fields(seed),
            "failures": [last],
            "wall_s": report.duration,
        }


def confusion_error_fields(seed: int) -> dict:
    """What a confusion row that raised holds: its hidden kind, and ``error`` as its answer."""
    from cardiocal.synth.phantom_effects import KINDS

    return {"hidden": KINDS[seed % len(KINDS)], "verdict": "error", "cause": "error"}


def table(rows: list[dict]) -> dict:
    """Counts of hidden kind (rows) against the answer (the cause: none, a candidate, unexplained,
    or error), the partial verdicts among them, and the share answered right per kind."""
    from cardiocal.synth.phantom_effects import KINDS

    columns = list(ANSWERS) + sorted({row["cause"] for row in rows} - set(ANSWERS))
    counts = {kind: {column: 0 for column in columns} for kind in KINDS}
    partial = {kind: 0 for kind in KINDS}
    right = {kind: [0, 0] for kind in KINDS}
    value_wrong = {kind: 0 for kind in KINDS}
    for row in rows:
        counts[row["hidden"]][row["cause"]] += 1
        partial[row["hidden"]] += row["verdict"] == "partial"
        right[row["hidden"]][0] += bool(row.get("answer_right"))
        right[row["hidden"]][1] += 1
        value_wrong[row["hidden"]] += bool(row.get("value_failure"))
    return {
        "columns": columns,
        "counts": counts,
        "partial": partial,
        "right": right,
        "value_wrong": value_wrong,
    }


def format_table(summary: dict) -> str:
    columns = summary["columns"]
    heads = [f"{k + 1:>4d}" for k in range(len(columns))]
    lines = ["answers: " + ", ".join(f"{k + 1} {name}" for k, name in enumerate(columns))]
    lines.append("hidden \\ answer".ljust(22) + "".join(heads) + "  partial  right  value off")
    for kind, counts in summary["counts"].items():
        good, total = summary["right"][kind]
        lines.append(
            kind.ljust(22)
            + "".join(f"{counts[c]:4d}" for c in columns)
            + f"  {summary['partial'][kind]:7d}  {good}/{total}  {summary['value_wrong'][kind]:9d}"
        )
    return "\n".join(lines)


def run_chunk(seeds: list[int]) -> tuple[list[dict], int]:
    """The slow test on ``seeds`` in one pytest run (the clean truth runs shared): its rows and
    exit status."""
    from tests.phantom.hidden_phantom import format_row

    return run_slow_test(TEST, seeds, CaseRows(format_row, confusion_error_fields))


def run_slow_test(test: str, seeds: list[int], plugin: CaseRows) -> tuple[list[dict], int]:
    """The slow parametrised test ``test`` on ``seeds`` in one pytest run: the rows ``plugin``
    collected and the run's exit status."""
    import pytest

    status = pytest.main(
        [
            "-q",
            "-m",
            "slow",
            "-p",
            "no:cacheprovider",
            "--rootdir",
            str(ROOT),
            *(f"{ROOT / test}[{seed}]" for seed in seeds),
        ],
        plugins=[plugin],
    )
    return plugin.rows, int(status)


def main() -> None:
    sys.path.insert(0, str(ROOT))
    from tests.phantom.hidden_phantom import DETECTION_POWER, EVALUATION_SEEDS

    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument(
        "--seeds",
        type=int,
        nargs="*",
        default=list(EVALUATION_SEEDS),
        help=f"evaluation seeds ({EVALUATION_SEEDS.start}-{EVALUATION_SEEDS.stop - 1})",
    )
    parser.add_argument(
        "--jobs",
        type=int,
        default=1,
        help=(
            "pytest processes in parallel, one thread each, the seeds dealt round-robin; 2 only "
            "with nothing else running"
        ),
    )
    parser.add_argument(
        "--output", type=Path, default=ROOT / "results" / "benchmarks" / "confusion_phantom.json"
    )
    args = parser.parse_args()
    for variable in ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS"):
        os.environ[variable] = "1"
    from cardiocal.io import Meta, write_json

    start = time.perf_counter()
    chunks = [args.seeds[k :: args.jobs] for k in range(args.jobs)]
    with ProcessPoolExecutor(max_workers=args.jobs) as pool:
        results = list(pool.map(run_chunk, chunks))
    wall = time.perf_counter() - start
    rows = sorted(
        (row for chunk_rows, _ in results for row in chunk_rows), key=lambda row: row["seed"]
    )
    status = max(chunk_status for _, chunk_status in results)
    summary = table(rows)
    print(format_table(summary))
    failed = [row["seed"] for row in rows if row["failures"]]
    print(
        f"{len(rows)} cases, {len(failed)} failing {failed}; {wall:.0f} s wall, {args.jobs} job(s) "
        "of one thread"
    )
    params = {
        "test": TEST,
        "seeds": args.seeds,
        "jobs": args.jobs,
        "criterion": (
            "tests/phantom/hidden_phantom.py: right_verdicts (answer_right), value_check "
            "(value_failure)"
        ),
        "detection_power": DETECTION_POWER,
    }
    write_json(
        args.output,
        {
            "table": summary,
            "cases": rows,
            "wall_s": wall,
            "jobs": args.jobs,
            "threads_per_job": 1,
            "pytest_exit_status": status,
        },
        Meta(params=params),
    )
    sys.exit(1 if failed or len(rows) != len(args.seeds) else 0)


if __name__ == "__main__":
    main()
