"""The table of docs/phantom.md (block ``phantom:markers``) from the workflow's marker comparisons,
``results/compare/markers_case_<X>.json`` (rule compare_markers; run ``make run`` first): per case,
the w RMSE of each marker, the range of the v RMSE, the w peak errors (> 0 where the model
under-estimates |w| at the extension) and the largest LV and RV volume changes (Zhu 2014 eq. 13).

    .venv/bin/python benchmarks/marker_comparison_table.py           # rewrite the table in the docs
    .venv/bin/python benchmarks/marker_comparison_table.py --print   # print it only
"""

from __future__ import annotations

import argparse
from pathlib import Path

import yaml
from doc_blocks import publish
from paper_preset_table import bond_name

from cardiocal.phantom.compare_store import read_marker_comparison

ROOT = Path(__file__).resolve().parents[1]
DOC = ROOT / "docs" / "phantom.md"


def table(comparisons: dict[str, dict], bond: str) -> str:
    """The block: one row a case (``comparisons`` by case name), the apex bond named ``bond``."""
    lines = [
        "| case | apex bond | w RMSE, markers 1-4 (mm) | v RMSE (mm) "
        "| w peak error, markers 1-4 (mm) | LV / RV change max (%) |",
        "|---|---|---|---|---|---|",
    ]
    for case, c in comparisons.items():
        w = " ".join(f"{m['w']:.3f}" for m in c["rmse_mm"].values())
        v = [m["v"] for m in c["rmse_mm"].values()]
        peaks = " ".join(f"{e:+.3f}" for e in c["w_peak_error_mm"].values())
        volumes = c["volume_change_percent"]
        lines.append(
            f"| {case} | {bond} | {w} | {min(v):.3f}-{max(v):.3f} | {peaks} "
            f"| {volumes['lv']['max']:.2f} / {volumes['rv']['max']:.2f} |"
        )
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--print", action="store_true", help="print the table, leave the docs")
    args = parser.parse_args()
    config = yaml.safe_load((ROOT / "config" / "config.yaml").read_text())
    results = ROOT / config["results_dir"]
    comparisons = {
        case: read_marker_comparison(results / "compare" / f"markers_case_{case}.json")
        for case in config["cases"]
    }
    publish(DOC, "phantom:markers", table(comparisons, bond_name(config)), args.print)


if __name__ == "__main__":
    main()
