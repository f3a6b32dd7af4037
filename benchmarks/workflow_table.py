"""Per-rule table of a workflow run from Snakemake's benchmark files (``benchmark:`` of every rule).

For each rule: the number of jobs, wall time (largest and summed), CPU time summed, peak resident
memory (largest max_rss), mean CPU load, the resources the rule declares (from a dry run of the
workflow), and the resources the measured figures call for under the project's rule:

    mem_mb  = max(500, 2 x the largest max_rss, rounded up to 100 MB)
    runtime = max(5, 3 x the longest wall time, rounded up to a minute)   # minutes

The factors leave room for other processes on the same cores and for data larger than the
phantom's. A rule whose measured peak memory or wall time exceeds what it declares is flagged with
"!".

The budget (on 2 cores): a full build within :data:`BUDGET` ``build_wall_s`` of wall time and
``cpu_s`` of CPU summed over the rules. The build's wall time is the span of its jobs,
from the earliest job's start (its benchmark file's modification time less its wall time) to the
last job's end, so the table is of a full build only (``rm -rf results; make run``). ``--docs``
writes the budget table into docs/workflow.md (block ``workflow:budget``) and
``results/benchmarks/workflow_budget.json``.

    .venv/bin/python benchmarks/workflow_table.py          # results/benchmarks of this checkout
    .venv/bin/python benchmarks/workflow_table.py --workdir /tmp/clone
    .venv/bin/python benchmarks/workflow_table.py --docs
"""

from __future__ import annotations

import argparse
import csv
import math
import re
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
#: a full build on 2 cores: wall time of the build, CPU summed over its rules
BUDGET = {"build_wall_s": 600.0, "cpu_s": 1000.0}


def read_benchmarks(folder: Path) -> dict[str, list[dict[str, float]]]:
    """{rule: [one row a job]}; the rule is the first path component below ``folder``; each row
    with ``end`` (the file's modification time, s since the epoch)."""
    rows: dict[str, list[dict[str, float]]] = {}
    for path in sorted(folder.rglob("*.tsv")):
        rule = path.relative_to(folder).parts[0].removesuffix(".tsv")
        with path.open() as handle:
            for row in csv.DictReader(handle, delimiter="\t"):
                values = {
                    k: float(v) for k, v in row.items() if k != "h:m:s" and v not in ("", "NA")
                }
                rows.setdefault(rule, []).append(values | {"end": path.stat().st_mtime})
    return rows


def rule_summaries(rows: dict[str, list[dict[str, float]]]) -> dict[str, dict[str, float]]:
    """Per rule, most CPU first: jobs, wall (largest and summed), CPU (summed), mean load and
    peak memory."""
    summaries = {
        rule: {
            "jobs": len(js),
            "wall_max_s": max(j["s"] for j in js),
            "wall_sum_s": sum(j["s"] for j in js),
            "cpu_s": sum(j.get("cpu_time", 0.0) for j in js),
            "load_percent": sum(j.get("mean_load", 0.0) for j in js) / len(js),
            "rss_mb": max(j["max_rss"] for j in js),
        }
        for rule, js in rows.items()
    }
    return dict(sorted(summaries.items(), key=lambda item: -item[1]["cpu_s"]))


def budget(rows: dict[str, list[dict[str, float]]]) -> dict:
    """Per rule (:func:`rule_summaries`); the build's span and CPU against :data:`BUDGET` (module
    docstring)."""
    jobs = [job for rule in rows.values() for job in rule]
    span = max(j["end"] for j in jobs) - min(j["end"] - j["s"] for j in jobs)
    per_rule = rule_summaries(rows)
    return {
        "rules": per_rule,
        "build_wall_s": span,
        "cpu_s": sum(r["cpu_s"] for r in per_rule.values()),
        "budget": BUDGET,
    }


def markdown(report: dict) -> str:
    """The docs table of :func:`budget`."""
    lines = [
        "| rule | jobs | wall, largest job (s) | CPU, all jobs (s) | peak memory (MB) |",
        "|---|---|---|---|---|",
    ]
    for rule, r in report["rules"].items():
        lines.append(
            f"| `{rule}` | {r['jobs']} | {r['wall_max_s']:.0f} | {r['cpu_s']:.0f} | "
            f"{r['rss_mb']:.0f} |"
        )
    wall, cpu, target = report["build_wall_s"], report["cpu_s"], report["budget"]

    def verdict(value: float, limit: float) -> str:
        return "met" if value <= limit else "not met"

    lines += [
        "",
        (
            f"Build (span of its jobs): {wall / 60:.1f} min against "
            f"{target['build_wall_s'] / 60:.0f} min ({verdict(wall, target['build_wall_s'])}); CPU "
            f"summed over the rules: {cpu:.0f} s against {target['cpu_s']:.0f} s "
            f"({verdict(cpu, target['cpu_s'])})."
        ),
    ]
    return "\n".join(lines)


def declared_resources(workdir: Path) -> dict[str, dict[str, str]]:
    """{rule: {"threads", "mem_mb", "runtime"}} from a forced dry run of the workflow."""
    run = subprocess.run(
        [sys.executable, "-m", "snakemake", "--dry-run", "--forceall", "--cores", "2"],
        cwd=workdir,
        capture_output=True,
        text=True,
        check=True,
    )
    declared: dict[str, dict[str, str]] = {}
    for block in re.split(r"\n(?=(?:local)?rule \w+:\n)", run.stdout + run.stderr):
        head = re.match(r"(?:local)?rule (\w+):\n", block)
        resources = re.search(r"^    resources: (.*)$", block, flags=re.MULTILINE)
        if head and resources:
            fields = dict(
                item.split("=", 1) for item in resources.group(1).split(", ") if "=" in item
            )
            threads = re.search(r"^    threads: (\d+)$", block, flags=re.MULTILINE)
            declared[head.group(1)] = {
                "threads": threads.group(1) if threads else "1",
                "mem_mb": fields.get("mem_mb", "-"),
                "runtime": fields.get("runtime", "-"),
            }
    return declared


def suggested(rss_mb: float, wall_s: float) -> tuple[int, int]:
    """(mem_mb, runtime in minutes) under the rule of the module docstring."""
    return max(500, 100 * math.ceil(2 * rss_mb / 100)), max(5, math.ceil(3 * wall_s / 60))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--workdir",
        type=Path,
        default=REPO,
        help="the workflow's directory (default: this checkout)",
    )
    parser.add_argument(
        "--results", default="results", help="results folder, relative to --workdir"
    )
    parser.add_argument(
        "--docs",
        action="store_true",
        help=(
            "write the budget table into docs/workflow.md and "
            "results/benchmarks/workflow_budget.json"
        ),
    )
    args = parser.parse_args()
    rows = read_benchmarks(args.workdir / args.results / "benchmarks")
    if not rows:
        sys.exit(
            f"{args.workdir / args.results / 'benchmarks'}: no benchmark files (run the workflow "
            "first)"
        )
    declared = declared_resources(args.workdir)
    header = (
        f"{'rule':<22}{'jobs':>5}{'wall max s':>11}{'wall sum s':>11}{'cpu sum s':>10}"
        f"{'load %':>7}{'rss MB':>8}  {'declared thr/mem/min':<22}{'measured-based mem/min':<22}"
    )
    print(header)
    print("-" * len(header))
    report = budget(rows)
    for rule, r in report["rules"].items():
        mem, runtime = suggested(r["rss_mb"], r["wall_max_s"])
        d = declared.get(rule, {"threads": "?", "mem_mb": "?", "runtime": "?"})
        flag = ""
        if d["mem_mb"].isdigit() and r["rss_mb"] > float(d["mem_mb"]):
            flag += "!mem "
        if d["runtime"].isdigit() and r["wall_max_s"] > 60 * float(d["runtime"]):
            flag += "!time"
        print(
            f"{rule:<22}{r['jobs']:>5}{r['wall_max_s']:>11.1f}{r['wall_sum_s']:>11.1f}"
            f"{r['cpu_s']:>10.1f}{r['load_percent']:>7.0f}{r['rss_mb']:>8.0f}  "
            f"{d['threads'] + '/' + d['mem_mb'] + '/' + d['runtime']:<22}{f'{mem}/{runtime}':<22}"
            f"{flag}"
        )
    print("-" * len(header))
    total_wall = sum(r["wall_sum_s"] for r in report["rules"].values())
    print(
        f"{'all jobs':<22}{sum(r['jobs'] for r in report['rules'].values()):>5}{'':>11}"
        f"{total_wall:>11.1f}{report['cpu_s']:>10.1f}"
    )
    table = markdown(report)
    print(table.splitlines()[-1])
    if args.docs:
        from doc_blocks import write_block

        from cardiocal.io import Meta, write_json

        write_json(
            args.workdir / args.results / "benchmarks" / "workflow_budget.json",
            report,
            Meta(params={"workdir": str(args.workdir)}),
        )
        write_block(REPO / "docs" / "workflow.md", "workflow:budget", table)


if __name__ == "__main__":
    main()
