"""The shipped phantom and fibre data's discrepancy results against their truth: a block of
docs/discrepancy.md (``discrepancy:shipped``).

    .venv/bin/python benchmarks/discrepancy_shipped_table.py          # after make run
    .venv/bin/python benchmarks/discrepancy_shipped_table.py --print  # print only

Reads ``results/discrepancy/phantom.json`` and ``fiber.json`` (rules discrepancy_phantom and
discrepancy_fiber) and the truth they were written from (data/truth/truth.yaml, which the workflow
never reads): for each family the verdict, the best candidate with the share of the misfit it
explains and its held-out gain, the baseline's held-out misfit, and the candidate's parameter with
its noise-only and model-error standard errors, its 95 % interval (``uncertainty_method``) and
whether the interval holds the truth (the fibre's in the candidate's linear form:
:func:`equivalent_delay_s_per_strain`). The 0D family has its own block (``cavity0d:shipped``).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import yaml
from doc_blocks import publish

from cardiocal.discrepancy.report_store import read_discrepancy
from cardiocal.units import unit_suffix

ROOT = Path(__file__).resolve().parents[1]
DOC = ROOT / "docs" / "discrepancy.md"


def equivalent_delay_s_per_strain(truth: dict) -> tuple[float, list[float]]:
    """The shipped truth's relaxation delay in the candidate's terms, and its preload strains.

    The truth delays relaxation by D max(e_ref - e_p, 0) (``data/truth/truth.yaml``); the
    candidate by D' (e_ref - e_p), with the activation's duration refitted, so the twitches
    identify only the difference of the delays between the preloads:
    D' = D (max(e_ref - e_lo, 0) - max(e_ref - e_hi, 0)) / (e_hi - e_lo), e_lo and e_hi the
    truth's preload strains (its passive equilibria under the two preloads,
    :func:`cardiocal.reduced.fiber1d.passive_stretch`). With every preload strain below e_ref,
    D' = D."""
    from cardiocal.reduced.fiber1d import Fiber, passive_stretch
    from cardiocal.synth.papillary import truth_law

    section = truth["papillary"]
    extra, specimen = section["preload_dependent_relaxation"], section["specimen"]
    fiber = Fiber(
        specimen["length_mm"] * 1e-3,
        specimen["radius_mm"] * 1e-3,
        int(section["elements"]),
        float(section["density_kg_m3"]),
    )
    preloads_n = np.array(sorted(section["preloads_mn"].values()), dtype=float) * 1e-3
    low, high = 0.5 * (passive_stretch(truth_law(truth), fiber, preloads_n) ** 2 - 1.0)
    reference, delay = float(extra["reference_strain"]), float(extra["delay_s_per_strain"])
    shift = delay * (max(reference - low, 0.0) - max(reference - high, 0.0))
    return float(shift / (high - low)), [float(low), float(high)]


def truths(truth: dict) -> dict[str, dict[str, float]]:
    """The hidden effects' values in the candidates' parameters: the phantom's base compliance
    c = mu / k, the fibre's relaxation delay per unit of strain (its equivalent in the candidate's
    form: :func:`equivalent_delay_s_per_strain`)."""
    run = truth["truth_run"]
    return {
        "phantom": {
            "compliance_mm": run["shear_modulus_kpa"] / run["base_stiffness_kpa_per_mm"],
        },
        "fiber": {"delay_s_per_strain": equivalent_delay_s_per_strain(truth)[0]},
    }


def _interval(pair) -> str:
    return "-" if pair is None else f"{100 * pair[0]:.0f} to {100 * pair[1]:.0f} %"


def rows(results: dict[str, dict], truth: dict[str, dict[str, float]]) -> list[str]:
    """One row a family and parameter of its best candidate."""
    lines = []
    for family, result in results.items():
        best = result["best_candidate"]["name"]
        entry = next(r for r in result["ranking"] if r["name"] == best)
        gain = entry.get("heldout_gain_percent")
        for parameter in entry.get("parameters", []):
            name = parameter["name"]
            low, high = parameter["ci95"]
            true = truth[family].get(name)
            holds = "-" if true is None else "yes" if low <= true <= high else "**no**"
            lines.append(
                f"| {family} | `{result['verdict']}` | `{best}` "
                f"| {100 * entry['explained_fraction']:.0f} % "
                f"({_interval(entry.get('explained_fraction_ci95'))}) "
                f"| {result['baseline_heldout_rmse']:.2f} "
                f"| {'-' if gain is None else f'{gain:.0f} %'} "
                f"| `{name}` {parameter['value']:.5g}{unit_suffix(parameter['units'])} "
                f"| {parameter['standard_error']:.2g} "
                f"| {parameter.get('model_error_standard_error', float('nan')):.2g} "
                f"| {low:.5g} to {high:.5g}{unit_suffix(parameter['units'])} "
                f"| {'-' if true is None else f'{true:.5g}'} | {holds} |"
            )
    return lines


def table(results: dict[str, dict], truth: dict[str, dict[str, float]]) -> str:
    """The block: the table, then each family's interval method."""
    lines = [
        "| family | verdict | best candidate | explains (95 % CI) | baseline held-out misfit "
        "(noise SDs) | held-out gain | parameter | noise-only SE | model-error SE "
        "| 95 % interval | truth | holds the truth |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
        *rows(results, truth),
        "",
    ]
    lines += [f"- {family}: {r['uncertainty_method']}." for family, r in results.items()]
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--print", action="store_true", help="print the block, leave the docs")
    args = parser.parse_args()
    config = yaml.safe_load((ROOT / "config" / "config.yaml").read_text())
    results_dir = ROOT / config["results_dir"] / "discrepancy"
    results = {
        family: read_discrepancy(results_dir / f"{family}.json") for family in ("phantom", "fiber")
    }
    truth = truths(yaml.safe_load((ROOT / "data" / "truth" / "truth.yaml").read_text()))
    publish(DOC, "discrepancy:shipped", table(results, truth), args.print)


if __name__ == "__main__":
    main()
