"""The bad-input corpus table of docs/workflow.md, from running the corpus (tests/corpus/cases.py).

    .venv/bin/python benchmarks/bad_input_corpus.py           # rewrite the table in the docs
    .venv/bin/python benchmarks/bad_input_corpus.py --print   # print it only

Each malformed input is applied to a copy of data/raw (or of the shipped config) and run through
the entry point a rule runs first; the table gives the format, the mistake, the one line the user
sees (paths relative to the copied raw folder) and whether the earlier result at the output
path changed. Writes
``results/benchmarks/bad_input_corpus.json`` and replaces the text between
``<!-- corpus:begin -->`` and ``<!-- corpus:end -->`` in docs/workflow.md.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[1]
DOC = ROOT / "docs" / "workflow.md"
sys.path.insert(0, str(ROOT))

from doc_blocks import publish  # noqa: E402 (benchmarks/, the script's folder)

from tests.corpus.cases import CASES, PREVIOUS_RESULT, run_case  # noqa: E402


def rows() -> list[dict]:
    config = yaml.safe_load((ROOT / "config" / "config.yaml").read_text())
    out = []
    for case in CASES:
        with tempfile.TemporaryDirectory() as folder:
            try:
                line, outputs = run_case(case, Path(folder), config)
                written = (
                    any(path.read_bytes() != PREVIOUS_RESULT for path in outputs)
                    if outputs
                    else None
                )
            except AssertionError as error:
                line, written = f"(no error: {error})", True
            shown = line.replace(str(Path(folder) / "raw") + "/", "data/raw/")
        out.append(
            {"format": case.fmt, "mistake": case.what, "line": shown, "output_written": written}
        )
    return out


def table(entries: list[dict]) -> str:
    lines = [
        (
            "| format | mistake | the line on the console (`cardiocal: ...`) | earlier result "
            "changed |"
        ),
        "|---|---|---|---|",
    ]
    for e in entries:
        written = (
            "no"
            if e["output_written"] is False
            else ("**yes**" if e["output_written"] else "- (a reader)")
        )
        lines.append(
            f"| {e['format']} | {e['mistake']} | `{e['line'].replace('|', '/')}` | {written} |"
        )
    lines.append(
        f"\n{len(entries)} malformed inputs; each is a case of `tests/corpus/test_corpus.py`."
    )
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--print", action="store_true", help="print the table, leave the docs")
    args = parser.parse_args()
    entries = rows()
    out = ROOT / "results" / "benchmarks" / "bad_input_corpus.json"
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(entries, indent=2) + "\n")
    publish(DOC, "corpus", table(entries), args.print)


if __name__ == "__main__":
    main()
