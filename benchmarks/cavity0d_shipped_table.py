"""The shipped PV recording's 0D discrepancy against its truth: a block of docs/discrepancy.md.

    .venv/bin/python benchmarks/cavity0d_shipped_table.py          # after make run
    .venv/bin/python benchmarks/cavity0d_shipped_table.py --print  # print only

Reads ``results/discrepancy/cavity0d.json`` (rule discrepancy_cavity0d) and the truth of the
shipped loop (``pv_loop`` in data/truth/truth.yaml, which the workflow never reads) and writes the
block ``cavity0d:shipped``: the verdict, and every refitted base parameter's truth against its
value and 95 % interval before and after the extension (``uncertainty_method`` of the JSON), with
whether the interval covers the truth. The passive scale has no truth in these terms: the truth's
muscle is the papillary phantom's, the model's the fibre calibration's.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import yaml
from doc_blocks import publish

from cardiocal.discrepancy.report_store import read_discrepancy
from cardiocal.units import unit_suffix

ROOT = Path(__file__).resolve().parents[1]
DOC = ROOT / "docs" / "discrepancy.md"


def truth_values(truth: dict, config: dict) -> dict[str, float]:
    """The shipped loop's truth in the terms of the calibration's parameters (the atrial scale is
    the truth's atrial peak over the config's; the drift the catheter's)."""
    loop = truth["pv_loop"]
    values = {"sigma0_pa": float(loop["sigma0_pa"])}
    values |= {
        f"circulation.{k}": float(loop["circulation"][k])
        for k in ("Rp_pa_s_m3", "Cp_m3_per_pa", "Rd_pa_s_m3", "Cd_m3_per_pa")
    }
    values["atrial_pressure_scale"] = max(loop["atrial_pressure"]["pressure_pa"]) / max(
        config["cavity0d"]["atrial_pressure"]["pressure_pa"]
    )
    values["volume_drift_m3_per_s"] = float(loop["catheter"]["drift_m3_per_s"])
    return values


def table(result: dict, truth: dict[str, float]) -> str:
    lines = [f"Verdict `{result['verdict']}`, cause `{result['cause']}`"]
    if result.get("explained_fraction") is not None:
        share, (low, high) = result["explained_fraction"], result["explained_fraction_ci95"]
        gain, (g_low, g_high) = result["gain_percent"], result["gain_ci95"]
        lines[0] += (
            f": it explains {100 * share:.0f} % of the excess held-out misfit (95 % CI "
            f"{100 * low:.0f} to {100 * high:.0f} %) and cuts the held-out error beyond the "
            f"parameters' error by {gain:.0f} % (95 % CI {g_low:.0f} to {g_high:.0f} %)"
        )
    discovery = result.get("discovery")
    if discovery and discovery["terms"]:
        lead = discovery["terms"][0]
        lines[0] += (
            f"; the discovery's leading term: {lead['description']} (held-out gain "
            f"{discovery['heldout_gain_percent']:.0f} %)"
        )
    lines[0] += f". Intervals: {result['uncertainty_method']}."
    lines += [
        "",
        (
            "| parameter | truth | baseline (95 % interval) | covers | extended (95 % interval) | "
            "covers |"
        ),
        "|---|---|---|---|---|---|",
    ]
    covered = {"baseline": 0, "extended": 0}
    judged = 0
    for row in result["base_parameter_shift"] or [
        {"name": p["name"], "baseline": p["value"], "baseline_ci95": p["ci95"]}
        for p in result["baseline_parameters"]
    ]:
        name = row["name"]
        value = truth.get(name)
        cells = []
        for which in ("baseline", "extended"):
            if which not in row:
                cells += ["-", "-"]
                continue
            low, high = row[f"{which}_ci95"]
            inside = value is not None and low <= value <= high
            covered[which] += inside
            cells += [
                f"{row[which]:.4g} ({low:.4g} to {high:.4g})",
                "-" if value is None else ("yes" if inside else "**no**"),
            ]
        judged += value is not None
        lines.append(
            f"| `{name}` | {'-' if value is None else f'{value:.4g}'} | " + " | ".join(cells) + " |"
        )
    lines += [
        "",
        (
            f"Intervals covering the truth: baseline {covered['baseline']}/{judged}, with the "
            f"extension {covered['extended']}/{judged}."
        ),
    ]
    extension = "; ".join(
        (
            f"`{p['name']}` = {p['value']:.4g}{unit_suffix(p['units'])} (95 % interval "
            f"{p['ci95'][0]:.4g} to "
            f"{p['ci95'][1]:.4g})"
        )
        for p in result["extension_parameters"]
    )
    if extension:
        lines.append(
            f"The extension's parameters: {extension}; the truth's sac is exponential, so they "
            "have no truth in these terms."
        )
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--print", action="store_true")
    args = parser.parse_args()
    result = read_discrepancy(ROOT / "results" / "discrepancy" / "cavity0d.json")
    truth = yaml.safe_load((ROOT / "data" / "truth" / "truth.yaml").read_text())
    config = yaml.safe_load((ROOT / "config" / "config.yaml").read_text())
    publish(DOC, "cavity0d:shipped", table(result, truth_values(truth, config)), args.print)


if __name__ == "__main__":
    main()
