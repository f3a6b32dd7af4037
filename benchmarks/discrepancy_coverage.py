r"""Coverage of the discrepancy stage's stated intervals when the model is wrong.

Run (or with ``--family fiber``)::

    env -u OPENBLAS_CORETYPE -u OPENBLAS_L2_SIZE \
        .venv/bin/python benchmarks/discrepancy_coverage.py --family phantom --jobs 2

Runs the family's slow test through pytest, one thread a job (``--seeds`` picks some):

- phantom, ``tests/phantom/test_compliance_coverage.py::test_compliance_coverage_seed`` (seeds
  9000-9015): a truth on the 6 mm tube on a spring bed of compliance c in 1.5-6 mm (every fourth
  seed: fixed, c = 0), the stage with ``base_compliance`` alone on the 8 mm tube scaled radially
  by up to +-4 % (a segmentation's geometry error);
- phantom_segmented, ``test_compliance_coverage_segmented_seed`` of the same file (seeds
  9000-9031): the same cases with the stage's tube fitted to each case's own segmented image of
  the tube (tests/phantom/segmented_tube.py), a geometry error no term of the stage wrote;
- phantom_strain, ``tests/phantom/test_strain_witness.py::test_strain_witness_coverage_seed`` (seeds
  9300-9315): the same kind of truth and stage mesh, but the stage fits the tagged-MRI sector
  strains (Ezz, Erz of two sectors, 0.005 of noise) beside the markers, and is given the true
  drive and the markers' material points (no cameras): what the strain witness does to coverage;
- phantom_strain_exact_geometry, ``test_strain_witness_coverage_exact_geometry_seed`` of the same
  file: the same cases with the stage's tube unscaled (the geometry error taken out);
- phantom_strain_segmented, ``test_strain_witness_coverage_segmented_seed`` of the same file: the
  same cases with the stage's tubes and markers fitted to each case's own segmented image of the
  tube;
- phantom_registered_strain, ``test_registered_strain_coverage_seed`` of the same file (seeds
  9300-9315): the radial study's cases with the strains registered from the truth's motion rendered
  as tagged images, and the registration's error estimated on the stage's own motion
  (``phantom_registered_strain_without_term``: the same without that term);
- fiber, ``tests/discrepancy/test_fiber_hidden.py::test_relaxation_delay_coverage_seed`` (seeds
  9140-9179 and the clean ones of 9180-9299): another muscle with a linear preload-dependent
  delay of its activation in 0.05-0.2 s per strain (every fourth seed none), written by the
  generator on its finer discretisation, calibrated and analysed with
  ``preload_dependent_relaxation`` alone (the short protocol).

Prints one line a case (truth, verdict, value, the noise-only and witness standard errors, the 95 %
interval, covered or not) and the coverage of the stated witness intervals against the noise-only
ones (+-1.96 noise-only SE); targets: the intervals cover the truth in at least 90 % of the cases
with an effect, and at most 5 % of the clean cases get an interval that excludes 0. Writes
``results/benchmarks/coverage_<family>.json``; ``--docs`` writes the table into docs/discrepancy.md
(block ``coverage:<family>``); ``--merge A.json B.json`` writes that JSON from runs on disjoint
seeds (seeds added to a study) and ``--tabulate`` the table from it. Exit status 1 if a target is
missed or a case fails.
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from functools import partial
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
COVERAGE_TARGET, CLEAN_EXCLUSION_LIMIT = 0.90, 0.05


@dataclass(frozen=True)
class Family:
    """What differs between the families' coverage rows: the test, the seeds, the row keys'
    suffix (the phantom's are in mm), the parameter's name and units, and its printed digits."""

    test: str
    seeds_from: str
    suffix: str
    parameter: str
    units: str
    digits: int
    seeds_name: str = "COVERAGE_SEEDS"


FAMILIES = {
    "phantom": Family(
        "tests/phantom/test_compliance_coverage.py::test_compliance_coverage_seed",
        "tests.phantom.hidden_phantom",
        "_mm",
        "c",
        "mm",
        3,
    ),
    "phantom_segmented": Family(
        "tests/phantom/test_compliance_coverage.py::test_compliance_coverage_segmented_seed",
        "tests.phantom.hidden_phantom",
        "_mm",
        "c",
        "mm",
        3,
        "SEGMENTED_COVERAGE_SEEDS",
    ),
    "phantom_strain": Family(
        "tests/phantom/test_strain_witness.py::test_strain_witness_coverage_seed",
        "tests.phantom.test_strain_witness",
        "_mm",
        "c",
        "mm",
        3,
    ),
    "phantom_strain_exact_geometry": Family(
        "tests/phantom/test_strain_witness.py::test_strain_witness_coverage_exact_geometry_seed",
        "tests.phantom.test_strain_witness",
        "_mm",
        "c",
        "mm",
        3,
    ),
    "phantom_strain_segmented": Family(
        "tests/phantom/test_strain_witness.py::test_strain_witness_coverage_segmented_seed",
        "tests.phantom.test_strain_witness",
        "_mm",
        "c",
        "mm",
        3,
    ),
    "phantom_registered_strain": Family(
        "tests/phantom/test_strain_witness.py::test_registered_strain_coverage_seed",
        "tests.phantom.test_strain_witness",
        "_mm",
        "c",
        "mm",
        3,
        "REGISTERED_COVERAGE_SEEDS",
    ),
    "phantom_registered_strain_without_term": Family(
        "tests/phantom/test_strain_witness.py::test_registered_strain_coverage_without_its_term_seed",
        "tests.phantom.test_strain_witness",
        "_mm",
        "c",
        "mm",
        3,
        "REGISTERED_COVERAGE_SEEDS",
    ),
    "fiber": Family(
        "tests/discrepancy/test_fiber_hidden.py::test_relaxation_delay_coverage_seed",
        "tests.discrepancy.hidden_fiber",
        "",
        "delay",
        "s per strain",
        4,
    ),
}


def field(row: dict, name: str, family: Family):
    return (
        row[name + family.suffix]
        if name in ("truth", "value", "noise_se", "witness_se", "ci95")
        else row[name]
    )


def geometry_error(row: dict) -> str:
    """The stage mesh's geometry error in a phantom row: the radial scale, or the segmented mesh's
    threshold and its mean bore and outside radius errors."""
    if "radial_error" in row:
        return f"radial {100 * row['radial_error']:+.1f} %"
    return (
        f"threshold {row['threshold_fraction']:.2f}: bore {row['inner_radius_error_mm']:+.2f}, "
        f"outside {row['outer_radius_error_mm']:+.2f} mm"
    )


def format_row(row: dict, family: Family) -> str:
    if "ci95" + family.suffix not in row:
        return f"seed {row['seed']}: no fit ({row['verdict']})"
    low, high = field(row, "ci95", family)
    d = family.digits
    extra = f", {geometry_error(row)}" if family.suffix else ""
    return (
        f"seed {row['seed']} truth {family.parameter} {field(row, 'truth', family):.{d}f} "
        f"{family.units}{extra} -> {row['verdict']:11s} {family.parameter} = "
        f"{field(row, 'value', family):.{d}f}, noise-only se {field(row, 'noise_se', family):.2g}, "
        f"witness se {field(row, 'witness_se', family):.2g}, 95 % [{low:.{d}f}, {high:.{d}f}] "
        f"{'covers' if row['covered'] else 'MISSES'} (noise only: "
        f"{'covers' if row['noise_only_covered'] else 'misses'}) | {row['wall_s']:.0f} s"
    )


def summary_of(rows: list[dict], family: Family) -> dict:
    """Coverage over the cases with an effect, and how often a clean case's interval excludes 0."""
    fitted = [row for row in rows if "ci95" + family.suffix in row]
    compliant = [row for row in fitted if field(row, "truth", family) > 0]
    clean = [row for row in fitted if field(row, "truth", family) == 0]
    out = {
        "cases": len(rows),
        "compliant": len(compliant),
        "clean": len(clean),
        "covered": sum(row["covered"] for row in compliant),
        "noise_only_covered": sum(row["noise_only_covered"] for row in compliant),
        "clean_excluding_zero": sum(field(row, "ci95", family)[0] > 0 for row in clean),
        "clean_named": sum(row["stated"] for row in clean),
        "stated": sum(row["stated"] for row in compliant),
        "median_width": sorted(
            field(row, "ci95", family)[1] - field(row, "ci95", family)[0] for row in compliant
        )[len(compliant) // 2]
        if compliant
        else None,
    }
    if compliant and all(
        "markers_only_covered" in row for row in compliant
    ):  # the strain witness's study
        out["markers_only_covered"] = sum(row["markers_only_covered"] for row in compliant)
        ratios = sorted(
            row["width_ratio"] for row in compliant if row.get("width_ratio") is not None
        )
        out["median_width_ratio"] = ratios[len(ratios) // 2] if ratios else float("nan")
    out["coverage"] = out["covered"] / max(out["compliant"], 1)
    out["clean_exclusion"] = out["clean_excluding_zero"] / max(out["clean"], 1)
    out["met"] = (
        out["coverage"] >= COVERAGE_TARGET
        and out["clean_exclusion"] <= CLEAN_EXCLUSION_LIMIT
        and len(fitted) == len(rows)
    )
    return out


def docs_block(rows: list[dict], summary: dict, wall_s: float, jobs: int, family: Family) -> str:
    d, unit = family.digits, family.units
    geometry = "geometry error | " if family.suffix else ""
    lines = [
        (
            f"| seed | truth {family.parameter} ({unit}) | {geometry}verdict | {family.parameter} "
            f"({unit}) | noise-only SE | witness SE | 95 % interval | covers | noise-only covers |"
        ),
        "|---|---|---|---|---|---|---|---|---|" + ("---|" if family.suffix else ""),
    ]
    for row in rows:
        low, high = field(row, "ci95", family)
        radial = f"{geometry_error(row)} | " if family.suffix else ""
        lines.append(
            f"| {row['seed']} | {field(row, 'truth', family):.{d}f} | {radial}{row['verdict']} | "
            f"{field(row, 'value', family):.{d}f} | {field(row, 'noise_se', family):.2g} | "
            f"{field(row, 'witness_se', family):.2g} | {low:.{d}f} to {high:.{d}f} | "
            f"{'yes' if row['covered'] else '**no**'} | "
            f"{'yes' if row['noise_only_covered'] else 'no'} |"
        )
    s = summary
    lines += [
        "",
        (
            "- with an effect: the witness interval covers the truth in "
            f"{s['covered']}/{s['compliant']} cases ({100 * s['coverage']:.0f} %, target 90 %), "
            f"the noise-only interval in {s['noise_only_covered']}/{s['compliant']}; the stage "
            f"states the interval (names the cause) in {s['stated']}/{s['compliant']}; median "
            f"width {s['median_width']:.{d}f} {unit}"
        ),
    ]
    if "markers_only_covered" in s:
        lines.append(
            "- the markers alone (same runs): cover in "
            f"{s['markers_only_covered']}/{s['compliant']}; the strains make the interval "
            f"{s['median_width_ratio']:.2f} of its width (median)"
        )
    lines += [
        (
            f"- clean: {s['clean_excluding_zero']}/{s['clean']} intervals exclude 0 (target at "
            f"most 5 %); named in {s['clean_named']}/{s['clean']}"
        ),
        (
            f"- seeds {rows[0]['seed']}-{rows[-1]['seed']} ({len(rows)} cases); {wall_s / 60:.0f} "
            f"min wall with {jobs} job(s) of one thread"
        ),
    ]
    return "\n".join(lines)


def run_chunk(seeds: list[int], family_name: str) -> tuple[list[dict], int]:
    sys.path.insert(0, str(ROOT / "benchmarks"))
    from discrepancy_phantom_confusion import CaseRows, run_slow_test

    family = FAMILIES[family_name]
    return run_slow_test(
        family.test,
        seeds,
        CaseRows(lambda row: format_row(row, family), lambda seed: {"verdict": "error"}),
    )


def merge_runs(paths: list[Path], output: Path, family: Family) -> None:
    """One JSON from several runs of the same method on disjoint seeds: their rows by seed, the
    summed wall time, and every run's own params in ``meta``."""
    import json

    from cardiocal.io import Meta, write_json

    runs = [json.loads(path.read_text()) for path in paths]
    rows = sorted((row for run in runs for row in run["cases"]), key=lambda row: row["seed"])
    seeds = [row["seed"] for row in rows]
    if len(set(seeds)) != len(seeds):
        raise SystemExit(
            f"--merge: the runs share seeds {sorted({s for s in seeds if seeds.count(s) > 1})}"
        )
    summary = summary_of(rows, family)
    print(summary)
    params = {
        "test": family.test,
        "seeds": seeds,
        "merged": [json.loads(run["meta"]["params_json"]) for run in runs],
    }
    write_json(
        output,
        {
            "summary": summary,
            "cases": rows,
            "wall_s": sum(run["wall_s"] for run in runs),
            "jobs": max(run["jobs"] for run in runs),
        },
        Meta(params=params),
    )


def main() -> None:
    sys.path.insert(0, str(ROOT))
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--family", choices=sorted(FAMILIES), default="phantom")
    parser.add_argument("--seeds", type=int, nargs="*", help="default: the family's COVERAGE_SEEDS")
    parser.add_argument(
        "--jobs", type=int, default=1, help="pytest processes in parallel, one thread each"
    )
    parser.add_argument(
        "--docs", action="store_true", help="write the table into docs/discrepancy.md"
    )
    parser.add_argument(
        "--tabulate",
        action="store_true",
        help="write the docs table from the last run's JSON, running nothing",
    )
    parser.add_argument(
        "--merge",
        type=Path,
        nargs="+",
        metavar="JSON",
        help=(
            "write the family's JSON from the rows of these runs (seeds added to a study), running "
            "nothing"
        ),
    )
    args = parser.parse_args()
    family = FAMILIES[args.family]
    output = ROOT / "results" / "benchmarks" / f"coverage_{args.family}.json"
    if args.merge:
        merge_runs(args.merge, output, family)
        return
    if args.tabulate:
        import json

        sys.path.insert(0, str(ROOT / "benchmarks"))
        from doc_blocks import write_block

        last = json.loads(output.read_text())
        write_block(
            ROOT / "docs" / "discrepancy.md",
            f"coverage:{args.family}",
            docs_block(
                last["cases"],
                summary_of(last["cases"], family),
                last["wall_s"],
                last["jobs"],
                family,
            ),
        )
        return
    seeds = args.seeds or list(
        getattr(importlib.import_module(family.seeds_from), family.seeds_name)
    )
    for variable in ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS"):
        os.environ[variable] = "1"
    from cardiocal.io import Meta, write_json

    start = time.perf_counter()
    with ProcessPoolExecutor(max_workers=args.jobs) as pool:
        results = list(
            pool.map(
                partial(run_chunk, family_name=args.family),
                [seeds[k :: args.jobs] for k in range(args.jobs)],
            )
        )
    wall = time.perf_counter() - start
    rows = sorted((row for chunk, _ in results for row in chunk), key=lambda row: row["seed"])
    summary = summary_of(rows, family)
    print(summary)
    write_json(
        output,
        {"summary": summary, "cases": rows, "wall_s": wall, "jobs": args.jobs},
        Meta(params={"test": family.test, "seeds": seeds}),
    )
    if args.docs:
        sys.path.insert(0, str(ROOT / "benchmarks"))
        from doc_blocks import write_block

        write_block(
            ROOT / "docs" / "discrepancy.md",
            f"coverage:{args.family}",
            docs_block(rows, summary, wall, args.jobs, family),
        )
    sys.exit(0 if summary["met"] and all(not row.get("error") for row in rows) else 1)


if __name__ == "__main__":
    main()
