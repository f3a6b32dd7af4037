"""The confusion tables of docs/discrepancy.md, generated from the confusion benchmarks' JSON.

    .venv/bin/python benchmarks/confusion_tables.py            # rewrite the tables in the docs
    .venv/bin/python benchmarks/confusion_tables.py --print    # print them only

Reads ``results/benchmarks/confusion_phantom.json`` (benchmarks/discrepancy_phantom_confusion.py),
``results/benchmarks/confusion_fiber.json`` (benchmarks/discrepancy_fiber_confusion.py) and
``results/benchmarks/confusion_cavity0d.json`` (benchmarks/discrepancy_cavity0d_confusion.py) where
present, and replaces the text between ``<!-- confusion:<family>:begin -->`` and
``<!-- confusion:<family>:end -->`` in docs/discrepancy.md with the family's table: hidden kind
against the stage's cause, the partial verdicts among them, the right answers against the
targets and by the effect's size against the config's noise tolerance, the wrong answers, the
seeds and the wall time. A family without a JSON keeps its text.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from confusion_run import load_oracle
from doc_blocks import replace_block

from cardiocal.synth import cavity_effects, papillary_effects, phantom_effects

ROOT = Path(__file__).resolve().parents[1]
DOC = ROOT / "docs" / "discrepancy.md"
#: the candidate a hidden kind's physics belongs to, where the family names them differently
CANDIDATE_OF = {"cavity0d": cavity_effects.CANDIDATE_KINDS}
OUT_OF_LIST = {
    "phantom": phantom_effects.OUT_OF_LIST_KINDS,
    "fiber": papillary_effects.OUT_OF_LIST_KINDS,
    "cavity0d": cavity_effects.OUT_OF_LIST_KINDS,
}


def run_params(document: dict) -> dict:
    """The benchmark's parameters, as :class:`cardiocal.io.Meta` stores them (``params_json``)."""
    return json.loads(document["meta"]["params_json"])


def group(family: str, kind: str) -> str:
    return (
        "none"
        if kind == "none"
        else ("out_of_list" if kind in OUT_OF_LIST[family] else "candidate")
    )


def phantom_rows(document: dict) -> list[dict]:
    """(kind, cause, verdict, answer right, value off) of each phantom case."""
    return [
        {
            "kind": r["hidden"],
            "cause": r["cause"],
            "verdict": r["verdict"],
            "right": bool(r.get("answer_right")),
            "value_off": bool(r.get("value_failure")),
            "seed": r["seed"],
            "wall_s": r.get("wall_s", 0.0),
            "effect": r.get("effect_rms"),
            "power": r.get("detection_power"),
            "detectable": r.get("detectable"),
            "form": r.get("discovery_matches"),
            "failures": r["failures"],
        }
        for r in document["cases"]
    ]


def fiber_rows(document: dict) -> list[dict]:
    """(kind, cause, verdict, answer right, value off) of each fibre case: a parameter outside the
    plausible factor of the hidden size is the only failure that leaves the answer right."""
    rows = []
    for r in document["cases"]:
        value_off = [f for f in r["failures"] if "the effect's size in its terms" in f]
        rows.append(
            {
                "kind": r["kind"],
                "cause": r["cause"],
                "verdict": r["verdict"],
                "right": len(r["failures"]) == len(value_off),
                "value_off": bool(value_off),
                "seed": r["seed"],
                "wall_s": r.get("wall_s", 0.0),
                "effect": None,
                "failures": r["failures"],
                "absorbed": r.get("noise_free_misfit_sds"),
                "absorbed_within": r.get("absorbed_within_sds"),
            }
        )
    return rows


def markdown(family: str, rows: list[dict], document: dict) -> str:
    params = run_params(document)
    kinds = list(dict.fromkeys(r["kind"] for r in sorted(rows, key=lambda r: r["seed"])))
    kinds = (
        ["none"]
        + [k for k in kinds if group(family, k) == "candidate"]
        + [k for k in OUT_OF_LIST[family] if k in kinds]
    )
    candidate_of = CANDIDATE_OF.get(family, {})
    causes = list(
        dict.fromkeys(
            ["none"]
            + [candidate_of.get(k, k) for k in kinds if group(family, k) == "candidate"]
            + ["unexplained"]
            + sorted({r["cause"] for r in rows})
        )
    )
    lines = [
        "| hidden \\ cause | "
        + " | ".join(f"`{c}`" for c in causes)
        + " | of which partial | right | parameter off |",
        "|---" * (len(causes) + 4) + "|",
    ]
    for kind in kinds:
        mine = [r for r in rows if r["kind"] == kind]
        counts = [sum(r["cause"] == c for r in mine) for c in causes]
        lines.append(
            f"| `{kind}` | "
            + " | ".join(str(n) if n else "." for n in counts)
            + (
                f" | {sum(r['verdict'] == 'partial' for r in mine)} | "
                f"{sum(r['right'] for r in mine)}/{len(mine)} | "
                f"{sum(r['value_off'] for r in mine)} |"
            )
        )
    lines.append("")
    for name, target in load_oracle("hidden_fiber").TARGETS.items():
        mine = [r for r in rows if group(family, r["kind"]) == name]
        if mine:
            share = sum(r["right"] for r in mine) / len(mine)
            lines.append(
                f"- {name.replace('_', '-')} kinds: {sum(r['right'] for r in mine)}/{len(mine)} "
                f"right ({100 * share:.0f} %, target {100 * target:.0f} %: "
                f"{'met' if share >= target else 'not met'})"
            )
    powered = [r for r in rows if r.get("power") is not None]
    if powered:
        detectable = params["detection_power"]

        def band(mine: list[dict]) -> str:
            sizes = [r["effect"] for r in mine]
            return f"{sum(r['right'] for r in mine)}/{len(mine)} right" + (
                f" (effects {min(sizes):.2f}-{max(sizes):.2f} noise SDs)" if mine else ""
            )

        lines.append(
            "- by the stage's misfit test's power to detect the hidden effect "
            f"(`hidden_phantom.detection_power`, exact parameters): below {100 * detectable:.0f} % "
            f"(`none` also right) {band([r for r in powered if not r['detectable']])}; "
            f"{100 * detectable:.0f} % or more {band([r for r in powered if r['detectable']])}"
        )
    judged: dict[str, list[bool]] = {}
    for r in rows:
        if r.get("form") is not None and r["verdict"] in ("partial", "unexplained"):
            judged.setdefault(r["kind"], []).append(r["form"])
    if judged:
        lines.append(
            (
                "- the strongest discovered term has the hidden effect's form "
                "(`hidden_phantom.discovery_matches`: the slipping marker's own term, the other "
                "in-plane component for a rolled camera) in "
            )
            + ", ".join(f"{sum(forms)}/{len(forms)} `{kind}`" for kind, forms in judged.items())
            + " cases answered partial or unexplained"
        )
    absorbed = [r for r in sorted(rows, key=lambda r: r["seed"]) if r.get("absorbed") is not None]
    if absorbed:
        lines.append(
            (
                "- answered `none` where an effect was hidden, with the baseline's held-out "
                "misfit on the noise-free recording (`none` right within "
                f"{absorbed[0]['absorbed_within']:.2f} noise SDs): "
            )
            + "; ".join(f"seed {r['seed']} `{r['kind']}` {r['absorbed']:.2f} SDs" for r in absorbed)
        )
    wrong = [r for r in sorted(rows, key=lambda r: r["seed"]) if not r["right"] or r["value_off"]]
    if wrong:
        lines.append(
            "- wrong answers and parameters off the hidden magnitude (the effect's own RMS in the "
            "data, noise SDs, and the test's power to detect it, where known):"
        )
        lines += [
            f"  - seed {r['seed']} `{r['kind']}`"
            + (
                ""
                if r["effect"] is None
                else f" (effect {r['effect']:.2f} SDs, power {r['power']:.2f})"
            )
            + f": {'; '.join(r['failures'])}"
            for r in wrong
        ]
    seeds = sorted(r["seed"] for r in rows)
    jobs = document.get("jobs", 1)
    signal = params.get("signal")
    protocol = {
        None: "",
        "full": ", the shipped protocol",
        "short": ", the short protocol (three afterloads a preload, 0.4 s records)",
    }[signal]
    stopped = "" if params.get("complete", True) else ", the run stopped before its last seed"
    lines.append(
        f"- seeds {seeds[0]}-{seeds[-1]} ({len(seeds)} cases{protocol}{stopped}); "
        f"{document['wall_s'] / 60:.0f} min wall with {jobs} job(s) of one thread, "
        f"{sum(r['wall_s'] for r in rows) / len(rows):.0f} s a case"
    )
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument(
        "--print", action="store_true", help="print the tables, leave the docs alone"
    )
    args = parser.parse_args()
    text = DOC.read_text()
    for family, reader in (
        ("phantom", phantom_rows),
        ("fiber", fiber_rows),
        ("cavity0d", fiber_rows),
    ):
        path = ROOT / "results" / "benchmarks" / f"confusion_{family}.json"
        if not path.exists():
            continue
        document = json.loads(path.read_text())
        table = markdown(family, reader(document), document)
        if args.print:
            print(f"## {family}\n{table}\n")
            continue
        text = replace_block(text, f"confusion:{family}", table, str(DOC))
    if not args.print:
        DOC.write_text(text)


if __name__ == "__main__":
    main()
