r"""Wall time and peak memory of the Land et al. 2015 benchmark problems, level by level.

Each (problem, level) runs in a fresh Python process so that its peak resident memory
(``ru_maxrss``) is its own; the wall time (inside that process, after the imports) includes
meshing, the fibre field and the solve. Default: each problem at its converged mesh (the last
level of :data:`cardiocal.verification.land2015.LEVELS`); ``--levels`` gives others, ``--study``
every level of LEVELS. With ``--record`` each finished run is added to a JSON record at once (an
interrupted study keeps its finished levels; a rerun of a level replaces its entry), and ``--out``
then writes the verification outputs (land2015.json, csv, png;
:func:`cardiocal.verification.land2015.write_study`) from the record's runs on the LEVELS meshes, as
``cardiocal verify land2015`` does in one process.

    OMP_NUM_THREADS=1 MKL_NUM_THREADS=1 env -u OPENBLAS_CORETYPE -u OPENBLAS_L2_SIZE \
        .venv/bin/python benchmarks/land2015.py
    .venv/bin/python benchmarks/land2015.py --problems 3 --levels 1.5 2 \
        --record results/benchmarks/land2015_runs.json
    .venv/bin/python benchmarks/land2015.py --study \
        --record results/benchmarks/land2015_runs.json --out results/verification
    .venv/bin/python benchmarks/land2015.py --from-record \
        --record results/benchmarks/land2015_runs.json --out results/verification --docs

``--docs`` (with ``--out``) also writes the refinement table and the convergence verdict into
docs/verification.md (block ``verification:land2015``).
"""

from __future__ import annotations

import argparse
import datetime
import json
import subprocess
import sys
from pathlib import Path

CHILD = r"""
import json, resource, sys
from cardiocal.verification import land2015
problem, level = int(sys.argv[1]), float(sys.argv[2])
row = land2015.study_row(land2015.run(problem, level))
row["peak_mb"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
print(json.dumps(row))
"""


def measure(problem: int, level: float) -> dict:
    result = subprocess.run(
        [sys.executable, "-c", CHILD, str(problem), str(level)], capture_output=True, text=True
    )
    if result.returncode != 0:
        sys.exit(f"problem {problem} level {level:g} failed:\n{result.stderr[-3000:]}")
    return json.loads(result.stdout.strip().splitlines()[-1])


def record(path: Path, row: dict, library: str) -> None:
    """Add ``row`` to the JSON record at ``path``, replacing an entry of the same problem and
    level."""
    from json_record import add_to_record, thread_settings

    entry = {
        "row": row,
        "library": library,
        "finished_utc": datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
        "threads": thread_settings(),
    }
    add_to_record(path, entry, lambda e: (e["row"]["problem"], e["row"]["level"]))


def main() -> None:
    from cardiocal.provenance import script_source_hash
    from cardiocal.verification import land2015

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--problems", nargs="+", type=int, default=[1, 2, 3])
    parser.add_argument(
        "--levels",
        nargs="+",
        type=float,
        help="mesh levels of every listed problem (default: the finest of LEVELS)",
    )
    parser.add_argument("--study", action="store_true", help="every level of LEVELS")
    parser.add_argument("--record", type=Path, help="JSON record to add each finished run to")
    parser.add_argument(
        "--out",
        type=Path,
        help="write the verification outputs here from the record's runs on the LEVELS meshes",
    )
    parser.add_argument(
        "--from-record", action="store_true", help="run nothing: only write --out from --record"
    )
    parser.add_argument(
        "--docs", action="store_true", help="with --out: also write the table into the docs"
    )
    args = parser.parse_args()
    if args.out and not args.record:
        parser.error("--out needs --record")
    if args.docs and not args.out:
        parser.error("--docs needs --out")
    if args.from_record and not args.out:
        parser.error("--from-record needs --out")
    library = script_source_hash(land2015.__file__)
    jobs = [
        (problem, level)
        for problem in args.problems
        for level in (
            land2015.LEVELS[problem]
            if args.study
            else args.levels or [land2015.LEVELS[problem][-1]]
        )
        if not args.from_record
    ]
    if jobs:
        print(
            (
                f"{'problem':>7} {'level':>6} {'dofs':>8} {'newton':>6} {'wall s':>8} "
                f"{'peak MB':>8}  quantities (reference)"
            ),
            flush=True,
        )
    for problem, level in jobs:
        row = measure(problem, level)
        if args.record:
            record(args.record, row, library)
        reference = land2015.reference_scalars()
        values = ", ".join(
            f"{key}={value:.6g}" + (f" ({reference[key]:.6g})" if key in reference else "")
            for key, value in land2015.quantities(row).items()
        )
        print(
            (
                f"{problem:>7} {level:>6g} {row['dofs']:>8} {row['newton_iterations']:>6} "
                f"{row['wall_s']:>8.1f} {row['peak_mb']:>8.0f}  {values}"
            ),
            flush=True,
        )
    if args.out:
        entries = json.loads(args.record.read_text())
        rows = [
            e["row"] for e in entries if e["row"]["level"] in land2015.LEVELS[e["row"]["problem"]]
        ]
        stale = sorted({e["library"] for e in entries} - {library})
        if stale:
            print(
                (
                    f"note: some recorded runs used other library sources ({', '.join(stale)}; now "
                    f"{library})"
                ),
                flush=True,
            )
        for path in land2015.write_study(args.out, rows):
            print(f"wrote {path}")
        if args.docs:
            from doc_blocks import write_block

            write_block(
                Path(__file__).resolve().parents[1] / "docs" / "verification.md",
                "verification:land2015",
                markdown(entries, rows),
            )


#: how the table names each problem's quantities
_SHOWN = {
    1: ("p1_endpoint_x_mm", "p1_endpoint_y_mm", "p1_endpoint_z_mm"),
    2: ("p2_apex_endo_z_mm", "p2_apex_epi_z_mm", "p2_cavity_volume_mm3"),
    3: ("p3_apex_endo_z_mm", "p3_apex_epi_z_mm", "p3_cavity_volume_mm3"),
}


def _value(key: str, value: float) -> str:
    return (
        f"{value:,.1f}"
        if key.endswith("_mm3")
        else f"{value:.4f}"
        if "p1_" in key
        else f"{value:.3f}"
    )


def _signed(key: str, value: float) -> str:
    """A change of a quantity: volumes to 0.1 mm^3, lengths to 0.1 um."""
    return f"{value:+.1f}" if key.endswith("_mm3") else f"{value:+.4f}"


def _name(key: str) -> str:
    """A quantity's short name: 'x', 'endo', 'volume'."""
    for part, name in (
        ("endpoint_x", "x"),
        ("endpoint_y", "y"),
        ("endpoint_z", "z"),
        ("endo", "endo"),
        ("epi", "epi"),
        ("volume", "volume"),
    ):
        if part in key:
            return name
    return key


def markdown(entries: list[dict], rows: list[dict]) -> str:
    """The refinement table (one row a problem and level, the reference last), each problem's last
    refinement with the verdict, and the finest level's difference from the reference."""
    from cardiocal.verification import land2015

    threads = {value for e in entries for value in e["threads"].values() if value is not None} or {
        "unset"
    }
    groups: dict[int, list[dict]] = {}
    for row in sorted(rows, key=lambda r: (r["problem"], r["dofs"])):
        groups.setdefault(int(row["problem"]), []).append(row)
    lines = [
        f"Threads a run: {', '.join(sorted(threads))}.",
        "",
        "| problem | level | dofs | Newton (cut-backs) | wall s | peak MB | result (mm, mm^3) |",
        "|---|---|---|---|---|---|---|",
    ]
    for problem, group in groups.items():
        for row in group:
            level = f"h {row['level']:g} mm" if problem == 1 else f"ndiv {row['level']:g}"
            result = ", ".join(
                f"{_name(k)} {_value(k, row[k])}" for k in _SHOWN[problem] if k in row
            )
            lines.append(
                f"| {problem} | {level} | {int(row['dofs']):,} | {int(row['newton_iterations'])} "
                f"({int(row['cutbacks'])}) | {row['wall_s']:,.1f} | {row.get('peak_mb', 0):,.0f} "
                f"| {result} |"
            )
    reference = land2015.reference_scalars()
    lines.append(
        "| reference | | | | | | "
        + "; ".join(
            f"P{p} "
            + ", ".join(f"{_name(k)} {_value(k, reference[k])}" for k in keys if k in reference)
            for p, keys in _SHOWN.items()
        )
        + " |"
    )
    verdicts, differences, every = [], [], True
    for problem, group in groups.items():
        if len(group) < 2:
            continue
        judged = land2015.convergence(group)
        every = every and all(q["converged"] for q in judged.values())
        verdicts.append(
            f"P{problem} "
            + ", ".join(
                f"{_name(k)} {_signed(k, q['last_change'])}"
                + ("" if q["converged"] else " (not converged)")
                for k, q in judged.items()
                if k in _SHOWN[problem]
            )
        )
        differences.append(
            f"P{problem} "
            + ", ".join(
                f"{_name(k)} {_signed(k, q['difference_from_reference'])}"
                for k, q in judged.items()
                if q["difference_from_reference"] is not None
            )
        )
    lines += [
        "",
        f"Last refinement (tolerance {land2015.TOLERANCE_MM:g} mm; volumes 3 x "
        f"{land2015.TOLERANCE_MM:g} mm / r relative, r the equivalent sphere's radius): "
        + "; ".join(verdicts)
        + (": **every quantity converged**." if every else ": **not every quantity converged**."),
        "Difference from the reference at the finest level (mm, mm^3): "
        + "; ".join(differences)
        + ".",
    ]
    fitted = [
        f"P3 {_name(key)}: p = {fit[0]:.1f}, extrapolated {fit[1]:.3f} mm (reference "
        f"{reference[key]:.3f})"
        for key in ("p3_apex_endo_z_mm", "p3_apex_epi_z_mm")
        if len(groups.get(3, [])) == 3
        and (fit := power_law_limit([r["level"] for r in groups[3]], [r[key] for r in groups[3]]))
    ]
    if fitted:
        lines += [
            "",
            "Fitted v = v_inf + C ndiv^-p through the three levels: " + "; ".join(fitted) + ".",
        ]
    return "\n".join(lines)


def power_law_limit(levels: list[float], values: list[float]) -> tuple[float, float] | None:
    """(p, v_inf) of v = v_inf + C n^-p through three (level n, value v) points, or None if the
    changes do not shrink monotonically (no such p)."""
    from scipy.optimize import brentq

    n, v = levels, values
    ratio = (v[1] - v[0]) / (v[2] - v[1])

    def mismatch(p: float) -> float:
        return (n[0] ** -p - n[1] ** -p) / (n[1] ** -p - n[2] ** -p) - ratio

    if not (ratio > 0 and mismatch(0.05) * mismatch(20.0) < 0):
        return None
    p = brentq(mismatch, 0.05, 20.0)
    c = (v[2] - v[1]) / (n[2] ** -p - n[1] ** -p)
    return p, v[2] - c * n[2] ** -p


if __name__ == "__main__":
    main()
