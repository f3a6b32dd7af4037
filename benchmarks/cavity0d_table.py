"""The 0D speed table of docs/cavity0d.md (block ``cavity0d:speed``) from the speed benchmark's
JSON, ``results/benchmarks/cavity0d.json`` (``benchmarks/cavity0d.py``).

    .venv/bin/python benchmarks/cavity0d_table.py           # rewrite the table in the docs
    .venv/bin/python benchmarks/cavity0d_table.py --print   # print it only
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from doc_blocks import publish

ROOT = Path(__file__).resolve().parents[1]
DOC = ROOT / "docs" / "cavity0d.md"
SOURCE = ROOT / "results" / "benchmarks" / "cavity0d.json"
#: the benchmark's runs, as the table names them
RUNS = {
    "compiled_dt2ms": ("compiled beat", "2 ms"),
    "law_objects_dt2ms": ("law objects", "2 ms"),
    "compiled_dt4ms": ("compiled beat", "4 ms"),
    "law_objects_dt4ms": ("law objects", "4 ms"),
}


def table(figures: dict) -> str:
    """The block: each path's speed, the independent code's, and the Latin-hypercube sweep."""
    speed, independent, sweep = figures["speed"], figures["independent_code"], figures["sweep"]
    lines = [
        "| path | time step | beats to the periodic state | CPU (s) "
        "| x real time (CPU, one core) |",
        "|---|---|---|---|---|",
    ]
    for key, (path, step) in RUNS.items():
        run = speed[key]
        lines.append(
            f"| {path} | {step} | {run['beats']} | {run['cpu_s']:.4f} | "
            f"{run['x_real_time_cpu']:.0f} |"
        )
    difference = ", ".join(
        f"{name} {value:.1e}" for name, value in independent["relative_difference"].items()
    )
    low, high = sweep["beats_to_steady_state"]
    lines += [
        "",
        "The independent code (scipy Radau with events) took "
        f"{independent['independent']['beats']} beats in "
        f"{independent['independent']['cpu_s']:.1f} s of CPU: the compiled beat is "
        f"{independent['cpu_ratio']:.0f} x faster; their relative differences: {difference}.",
        f"A Latin hypercube of {sweep['count']} parameter sets: {sweep['newton_failures']} Newton "
        f"failures, {sweep['not_periodic']} not periodic within `cavity0d.max_cycles`, "
        f"{low}-{high} beats to the periodic state, {sweep['cpu_s']:.1f} s of CPU.",
    ]
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--print", action="store_true", help="print the table, leave the docs")
    args = parser.parse_args()
    if not SOURCE.is_file():
        sys.exit(f"{SOURCE}: not found (run benchmarks/cavity0d.py first)")
    publish(DOC, "cavity0d:speed", table(json.loads(SOURCE.read_text())), args.print)


if __name__ == "__main__":
    main()
