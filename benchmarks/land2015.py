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
        --record results/benchmarks/land2015_runs.json --out results/verification
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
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
    """Add ``row`` to the JSON record at ``path`` (replacing an entry of the same problem and
    level), atomically."""
    from cardiocal.io import atomic_path

    entries = json.loads(path.read_text()) if path.exists() else []
    entries = [
        e
        for e in entries
        if (e["row"]["problem"], e["row"]["level"]) != (row["problem"], row["level"])
    ]
    entries.append(
        {
            "row": row,
            "library": library,
            "finished_utc": datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
            "threads": {
                name: os.environ.get(name)
                for name in ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS")
            },
        }
    )
    with atomic_path(path) as tmp:
        tmp.write_text(json.dumps(entries, indent=1) + "\n")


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
    args = parser.parse_args()
    if args.out and not args.record:
        parser.error("--out needs --record")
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


if __name__ == "__main__":
    main()
