"""Confusion matrix of the phantom discrepancy stage over seeded hidden effects (issue 9).

Run: ``env -u OPENBLAS_CORETYPE -u OPENBLAS_L2_SIZE .venv/bin/python benchmarks/discrepancy_phantom_confusion.py``
Runs the slow test ``tests/phantom/test_discrepancy_phantom.py::test_hidden_effect_is_named_many_seeds``
(seeds 100-119 by default, ``--seeds`` picks some; four cases of every kind, "none" included) through
pytest, so the cases are the test's: its generator (:func:`cardiocal.synth.phantom_effects.run_hidden_case`
on the 8 mm tube with the tube truth of tests/phantom/conftest.py), its settings and its criterion
(:func:`~cardiocal.synth.phantom_effects.check_hidden_case`). One thread (OMP/MKL/OpenBLAS), cases in
sequence. Each case's row is recorded by the test (``record_property``); the script prints one
line a case, the confusion matrix (hidden x named, "none" included), the wall time, and writes
``results/benchmarks/confusion_phantom.json`` (per-seed table: hidden effect and value, named
cause, recovered value +- standard error, held-out gain, pass/fail). Exit status 1 if a case fails.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
TEST = "tests/phantom/test_discrepancy_phantom.py::test_hidden_effect_is_named_many_seeds"


class CaseRows:
    """pytest plugin: the ``case`` row each test recorded, or an error row for a case that raised
    before recording one."""

    def __init__(self):
        self.rows: list[dict] = []

    def pytest_runtest_logreport(self, report):
        if report.when != "call":
            if report.failed:  # set-up or tear-down error
                self.rows.append(self._error_row(report))
            return
        recorded = dict(report.user_properties)
        self.rows.append(recorded["case"] if "case" in recorded else self._error_row(report))
        row = self.rows[-1]
        from cardiocal.discrepancy.confusion import format_case

        print(f"\n{format_case(row)}  ({row.get('wall_s', report.duration):.0f} s)", flush=True)

    @staticmethod
    def _error_row(report) -> dict:
        from cardiocal.synth.phantom_effects import draw_effect

        seed = int(report.nodeid.rsplit("[", 1)[1].rstrip("]"))
        effect, value = draw_effect(seed)
        last = report.longreprtext.strip().splitlines()[-1] if report.longreprtext else "error"
        return {"seed": seed, "hidden": effect or "none", "truth": value, "named": "error", "failures": [last], "wall_s": report.duration}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--seeds", type=int, nargs="*", default=list(range(100, 120)), help="seeds of the slow test's range 100-119")
    parser.add_argument("--output", type=Path, default=ROOT / "results" / "benchmarks" / "confusion_phantom.json")
    args = parser.parse_args()
    for variable in ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS"):
        os.environ[variable] = "1"
    import pytest

    from cardiocal.discrepancy.confusion import confusion_matrix, format_confusion
    from cardiocal.io import Meta, write_json
    from cardiocal.synth.phantom_effects import LABELS, SURROGATE_TOLERANCE

    plugin = CaseRows()
    start = time.perf_counter()
    status = pytest.main(["-q", "-m", "slow", "-p", "no:cacheprovider", "--rootdir", str(ROOT), *(f"{ROOT / TEST}[{seed}]" for seed in args.seeds)], plugins=[plugin])
    wall = time.perf_counter() - start
    rows = sorted(plugin.rows, key=lambda row: row["seed"])
    matrix = confusion_matrix(rows, LABELS)
    print(format_confusion(matrix))
    failed = [row["seed"] for row in rows if row["failures"]]
    print(f"{len(rows)} cases, {len(failed)} failing {failed}; {wall:.0f} s wall, one thread (load average {os.getloadavg()[0]:.1f})")
    params = {"test": TEST, "seeds": args.seeds, "criterion": f"named = hidden (a hidden material_stiffening may be 'none'); |value - truth| < 3 se + {SURROGATE_TOLERANCE} |truth|; gain > 0"}
    write_json(args.output, {"confusion": matrix, "cases": rows, "wall_s": wall, "threads": 1, "load_average": os.getloadavg(), "pytest_exit_status": int(status)}, Meta(params=params))
    sys.exit(1 if failed or len(rows) != len(args.seeds) else 0)


if __name__ == "__main__":
    main()
