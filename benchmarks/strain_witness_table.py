"""What the tagged-MRI strains add to the shipped phantom's discrepancy: a block of
docs/discrepancy.md (``discrepancy:strain_witness``) from the workflow's own run on the preset
``config/presets/strain_witness.yaml``:

    .venv/bin/snakemake --cores 2 results/strain_witness/discrepancy/phantom.json \\
        --configfile config/config.yaml config/presets/strain_witness.yaml
    .venv/bin/python benchmarks/strain_witness_table.py           # table into the docs and JSON
    .venv/bin/python benchmarks/strain_witness_table.py --print   # print it only

Reads key ``strain_witness`` of the preset's ``phantom.json`` (every candidate fitted with the
strains and on the markers alone, on the same FE runs) and the truth it was written from
(data/truth/truth.yaml, which the workflow never reads): per candidate its value and 95 % interval
both ways, the width ratio and the noise-only standard error ratio (the information the strains
add; the width ratio also holds Student's t of more witnesses), and whether each interval holds
the truth's base compliance; then both verdicts, the strain series' noise SDs and the two costly
rules' wall times (their ``benchmark:`` files). Written to
``results/benchmarks/strain_witness_shipped.json`` too.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import yaml
from discrepancy_shipped_table import truths
from doc_blocks import publish
from presets import preset_config
from workflow_table import read_benchmarks

from cardiocal.io import atomic_path

ROOT = Path(__file__).resolve().parents[1]
DOC = ROOT / "docs" / "discrepancy.md"
PRESET = ROOT / "config" / "presets" / "strain_witness.yaml"
RECORD = ROOT / "results" / "benchmarks" / "strain_witness_shipped.json"
#: the candidate whose parameter the shipped truth holds, and that parameter
TRUTH_CANDIDATE, TRUTH_PARAMETER = "base_compliance", "compliance_mm"
#: the two analyses of a ``strain_witness`` row
ANALYSES = ("with_strains", "markers_only")


def summary(result: dict, truth_mm: float, rule_wall_s: dict[str, list[float]]) -> dict:
    """The record of the run: ``strain_witness`` of ``result`` (a phantom.json), the truth's
    compliance and whether each of its intervals holds it, and the rules' wall times (s)."""
    witness = result["strain_witness"]
    holds = {}
    row = witness["candidates"].get(TRUTH_CANDIDATE)
    if row is not None:
        holds = {
            label: bool(row[label]["ci95"][0] <= truth_mm <= row[label]["ci95"][1])
            for label in ANALYSES
        }
    return {
        "strain_witness": witness,
        "truth": {TRUTH_PARAMETER: truth_mm},
        "holds_truth": holds,
        "uncertainty_method": result.get("uncertainty_method"),
        "rule_wall_s": rule_wall_s,
    }


def markdown(record: dict) -> str:
    """The docs block of :func:`summary`'s record."""
    witness = record["strain_witness"]
    truth_mm = record["truth"][TRUTH_PARAMETER]
    lines = [
        "| candidate | parameter | with the strains | 95 % interval | markers alone | "
        "95 % interval | width ratio | noise-only SE ratio | holds the truth (with / alone) |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for name, row in witness["candidates"].items():
        both, alone = row["with_strains"], row["markers_only"]
        units = "dimensionless" if row["units"] == "1" else row["units"]
        holds = (
            " / ".join("yes" if record["holds_truth"][k] else "no" for k in ANALYSES)
            if name == TRUTH_CANDIDATE
            else "-"
        )
        lines.append(
            f"| `{name}` | `{row['parameter']}` ({units}) | {both['value']:#.4g} | "
            f"{both['ci95'][0]:#.4g} to {both['ci95'][1]:#.4g} | {alone['value']:#.4g} | "
            f"{alone['ci95'][0]:#.4g} to {alone['ci95'][1]:#.4g} | {row['width_ratio']:.2f} | "
            f"{row['standard_error_ratio']:.2f} | {holds} |"
        )
    sds = witness["noise_sd"].values()
    wall_s = record["rule_wall_s"]
    lines += [
        "",
        f"- verdict with the strains `{witness['verdict_with_strains']}`, on the markers alone "
        f"`{witness['verdict_markers_only']}`; the truth's base compliance {truth_mm:.4g} mm "
        "(data/truth/truth.yaml)",
        f"- {len(witness['series'])} strain series, noise SDs {min(sds):.3f}-{max(sds):.3f}; "
        f"intervals: {record['uncertainty_method']}",
        "- wall time: "
        + "; ".join(
            f"`{rule}` {', '.join(f'{s:.0f}' for s in sorted(times))} s"
            for rule, times in wall_s.items()
        ),
    ]
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--print", action="store_true", help="print the table only")
    args = parser.parse_args()
    results = ROOT / preset_config(PRESET)["results_dir"]
    path = results / "discrepancy" / "phantom.json"
    if not path.exists():
        raise SystemExit(f"{path}: missing (run the preset {PRESET.relative_to(ROOT)} first)")
    result = json.loads(path.read_text())
    if not result.get("strain_witness"):
        raise SystemExit(f"{path}: strain_witness: empty (not a run of the preset)")
    truth = yaml.safe_load((ROOT / "data" / "truth" / "truth.yaml").read_text())
    rows = read_benchmarks(results / "benchmarks")
    wall_s = {
        rule: [r["s"] for r in rows.get(rule, [])]
        for rule in ("bsdir_strain", "discrepancy_phantom")
    }
    record = summary(result, truths(truth)["phantom"][TRUTH_PARAMETER], wall_s)
    if not args.print:
        with atomic_path(RECORD) as tmp:
            tmp.write_text(json.dumps(record, indent=1) + "\n")
    publish(DOC, "discrepancy:strain_witness", markdown(record), args.print)


if __name__ == "__main__":
    main()
