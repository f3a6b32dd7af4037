"""The run loop the confusion benchmarks share: seeds through an oracle in worker processes.

Each benchmark (``discrepancy_fiber_confusion.py``, ``discrepancy_cavity0d_confusion.py``) keeps
its own arguments, oracle and case function; this module runs the cases, prints a line a case,
rewrites the JSON after every case (a stopped run keeps its prefix) and prints the scores.
"""

from __future__ import annotations

import importlib.util
import os
import time
from collections.abc import Callable, Iterable
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from types import ModuleType
from typing import Any

ROOT = Path(__file__).resolve().parents[1]


def one_blas_thread_per_process() -> None:
    """One BLAS/OpenMP thread in every worker; call before numpy is imported, so the workers inherit
    it."""
    for variable in ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS"):
        os.environ[variable] = "1"


def load_oracle(name: str) -> ModuleType:
    """``tests/discrepancy/<name>.py``, the oracle a benchmark runs cases through."""
    spec = importlib.util.spec_from_file_location(
        name, ROOT / "tests" / "discrepancy" / f"{name}.py"
    )
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def run_cases(
    run_seed: Callable[[int], dict],
    seeds: Iterable[int],
    hidden: ModuleType,
    params: dict[str, Any],
    output: Path,
    jobs: int,
) -> tuple[list[dict], float]:
    """Every seed's row (``run_seed`` in ``jobs`` processes), printed with ``hidden.format_row``;
    ``output`` holds ``confusion``, ``scores`` and ``cases`` of the rows so far, rewritten after
    each case and once complete (``params`` plus the seeds in its Meta). Returns the rows and the
    wall time (s)."""
    from cardiocal.io import Meta, write_json

    start = time.perf_counter()
    rows: list[dict] = []

    def write(done: bool) -> None:
        document = {
            "confusion": hidden.confusion(rows),
            "scores": hidden.scores(rows),
            "cases": rows,
            "wall_s": time.perf_counter() - start,
            "jobs": jobs,
        }
        write_json(
            output,
            document,
            Meta(params={**params, "seeds": [row["seed"] for row in rows], "complete": done}),
        )

    with ProcessPoolExecutor(max_workers=jobs) as pool:
        for row in pool.map(run_seed, seeds):
            row.pop("traceback", None)
            rows.append(row)
            print(hidden.format_row(row), flush=True)
            write(False)
    write(True)
    return rows, time.perf_counter() - start


def print_scores(hidden: ModuleType, rows: list[dict], wall_s: float, jobs: int) -> int:
    """The right answers by group against the oracle's targets and the wall time; the exit code
    (0 when every group with cases meets its target)."""
    scores = hidden.scores(rows)
    for name, score in scores.items():
        share = "-" if score["share"] is None else f"{100 * score['share']:.0f} %"
        print(
            f"{name}: {score['right']}/{score['cases']} right ({share}, target "
            f"{100 * score['target']:.0f} %)"
        )
    print(f"{len(rows)} cases, {wall_s:.0f} s wall with {jobs} job(s) of one thread")
    return 0 if all(score["met"] for score in scores.values() if score["cases"]) else 1
