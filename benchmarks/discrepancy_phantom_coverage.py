"""Coverage of the phantom's compliance interval when the model is wrong (issue 20).

Run: ``env -u OPENBLAS_CORETYPE -u OPENBLAS_L2_SIZE .venv/bin/python benchmarks/discrepancy_phantom_coverage.py --jobs 2``
Runs the slow test ``tests/phantom/test_compliance_coverage.py::test_compliance_coverage_seed``
(seeds 9000-9015 by default; ``--seeds`` picks some) through pytest, one thread a job: a truth on
the 6 mm tube on a spring bed of compliance c in 1.5-6 mm (every fourth seed: fixed, c = 0), the
stage with ``base_compliance`` alone on the 8 mm tube scaled radially by up to +-4 % (a
segmentation's geometry error). Prints one line a case (truth, radial error, verdict, value, the
noise-only and witness standard errors, the 95 % interval, covered or not) and the coverage of the
stated witness intervals against the noise-only ones (+-1.96 noise-only SE); targets (issue 20): the
intervals cover the truth in at least 90 % of the cases with c > 0, and at most 5 % of the clean
cases get an interval that excludes c = 0. Writes ``results/benchmarks/coverage_phantom.json``;
``--docs`` writes the table into docs/discrepancy.md (block ``coverage:phantom``). Exit status 1 if
a target is missed or a case fails.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
TEST = "tests/phantom/test_compliance_coverage.py::test_compliance_coverage_seed"
COVERAGE_TARGET, CLEAN_EXCLUSION_LIMIT = 0.90, 0.05


def format_row(row: dict) -> str:
    if "ci95_mm" not in row:
        return f"seed {row['seed']}: no compliance fit ({row['verdict']})"
    low, high = row["ci95_mm"]
    return (
        f"seed {row['seed']} truth c {row['truth_mm']:5.2f} mm, radial error {100 * row['radial_error']:+5.2f} % -> {row['verdict']:11s} "
        f"c = {row['value_mm']:.3f} mm, noise-only se {row['noise_se_mm']:.3f}, witness se {row['witness_se_mm']:.3f}, "
        f"95 % [{low:.3f}, {high:.3f}] {'covers' if row['covered'] else 'MISSES'} (noise only: {'covers' if row['noise_only_covered'] else 'misses'}) | {row['wall_s']:.0f} s"
    )


def summary_of(rows: list[dict]) -> dict:
    """Coverage over the cases with c > 0, and how often a clean case's interval excludes 0."""
    fitted = [row for row in rows if "ci95_mm" in row]
    compliant = [row for row in fitted if row["truth_mm"] > 0]
    clean = [row for row in fitted if row["truth_mm"] == 0]
    out = {
        "cases": len(rows),
        "compliant": len(compliant),
        "clean": len(clean),
        "covered": sum(row["covered"] for row in compliant),
        "noise_only_covered": sum(row["noise_only_covered"] for row in compliant),
        "clean_excluding_zero": sum(row["ci95_mm"][0] > 0 for row in clean),
        "clean_named": sum(row["stated"] for row in clean),
        "stated": sum(row["stated"] for row in compliant),
        "median_width_mm": sorted(row["ci95_mm"][1] - row["ci95_mm"][0] for row in compliant)[len(compliant) // 2] if compliant else None,
    }
    out["coverage"] = out["covered"] / max(out["compliant"], 1)
    out["clean_exclusion"] = out["clean_excluding_zero"] / max(out["clean"], 1)
    out["met"] = out["coverage"] >= COVERAGE_TARGET and out["clean_exclusion"] <= CLEAN_EXCLUSION_LIMIT and len(fitted) == len(rows)
    return out


def docs_block(rows: list[dict], summary: dict, wall_s: float, jobs: int) -> str:
    lines = [
        "| seed | truth c (mm) | radial error | verdict | c (mm) | noise-only SE | witness SE | 95 % interval | covers | noise-only covers |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for row in rows:
        low, high = row["ci95_mm"]
        lines.append(
            f"| {row['seed']} | {row['truth_mm']:.2f} | {100 * row['radial_error']:+.1f} % | {row['verdict']} | {row['value_mm']:.3f} | {row['noise_se_mm']:.3f} | "
            f"{row['witness_se_mm']:.3f} | {low:.2f} to {high:.2f} | {'yes' if row['covered'] else '**no**'} | {'yes' if row['noise_only_covered'] else 'no'} |"
        )
    s = summary
    lines += [
        "",
        f"- c > 0: the witness interval covers the truth in {s['covered']}/{s['compliant']} cases ({100 * s['coverage']:.0f} %, target 90 %), "
        f"the noise-only interval in {s['noise_only_covered']}/{s['compliant']}; the stage states the interval (names `base_compliance`) in {s['stated']}/{s['compliant']}; "
        f"median width {s['median_width_mm']:.2f} mm",
        f"- clean (c = 0): {s['clean_excluding_zero']}/{s['clean']} intervals exclude 0 (target at most 5 %); named in {s['clean_named']}/{s['clean']}",
        f"- seeds {rows[0]['seed']}-{rows[-1]['seed']} ({len(rows)} cases); {wall_s / 60:.0f} min wall with {jobs} job(s) of one thread",
    ]
    return "\n".join(lines)


def run_chunk(seeds: list[int]) -> tuple[list[dict], int]:
    import pytest

    sys.path.insert(0, str(ROOT / "benchmarks"))
    from discrepancy_phantom_confusion import CaseRows

    plugin = CaseRows(format_row, lambda seed: {"verdict": "error"})
    status = pytest.main(["-q", "-m", "slow", "-p", "no:cacheprovider", "--rootdir", str(ROOT), *(f"{ROOT / TEST}[{seed}]" for seed in seeds)], plugins=[plugin])
    return plugin.rows, int(status)


def main() -> None:
    sys.path.insert(0, str(ROOT))
    from tests.phantom.hidden_phantom import COVERAGE_SEEDS

    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--seeds", type=int, nargs="*", default=list(COVERAGE_SEEDS))
    parser.add_argument("--jobs", type=int, default=1, help="pytest sessions in parallel, one thread each")
    parser.add_argument("--output", type=Path, default=ROOT / "results" / "benchmarks" / "coverage_phantom.json")
    parser.add_argument("--docs", action="store_true", help="write the table into docs/discrepancy.md")
    args = parser.parse_args()
    for variable in ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS"):
        os.environ[variable] = "1"
    from cardiocal.io import Meta, write_json

    start = time.perf_counter()
    with ProcessPoolExecutor(max_workers=args.jobs) as pool:
        results = list(pool.map(run_chunk, [args.seeds[k :: args.jobs] for k in range(args.jobs)]))
    wall = time.perf_counter() - start
    rows = sorted((row for chunk, _ in results for row in chunk), key=lambda row: row["seed"])
    summary = summary_of(rows)
    print(summary)
    write_json(args.output, {"summary": summary, "cases": rows, "wall_s": wall, "jobs": args.jobs}, Meta(params={"test": TEST, "seeds": args.seeds}))
    if args.docs:
        sys.path.insert(0, str(ROOT / "benchmarks"))
        from doc_blocks import write_block

        write_block(ROOT / "docs" / "discrepancy.md", "coverage:phantom", docs_block(rows, summary, wall, args.jobs))
    sys.exit(0 if summary["met"] and all(not row.get("error") for row in rows) else 1)


if __name__ == "__main__":
    main()
