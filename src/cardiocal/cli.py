"""The ``cardiocal`` command: synthesize the digital-phantom data, run verifications, print the version."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import yaml

import cardiocal
from cardiocal.errors import CardiocalError


def _synth(args: argparse.Namespace) -> None:
    from cardiocal import synth

    truth = yaml.safe_load(Path(args.truth).read_text())
    stages = args.stage or list(synth.SYNTHESIZERS)
    for stage in stages:
        if stage not in synth.SYNTHESIZERS and stage not in synth.EXPENSIVE:
            known = ", ".join([*synth.SYNTHESIZERS, *(f"{name} (slow)" for name in synth.EXPENSIVE)])
            raise CardiocalError(f"unknown synth stage {stage!r}; known: {known}")
        seed = int(truth.get("seed", 0)) if args.seed is None else args.seed
        written = synth.load(stage)(truth, Path(args.out), seed)
        for path in written:
            print(f"[{stage}] wrote {path}")


def _verify(args: argparse.Namespace) -> None:
    from cardiocal.fe import verify

    names = args.name or list(verify.VERIFICATIONS)
    for name in names:
        if name not in verify.VERIFICATIONS:
            raise CardiocalError(f"unknown verification {name!r}; known: {', '.join(verify.VERIFICATIONS)}")
        path = verify.VERIFICATIONS[name](Path(args.out))
        print(f"[verify {name}] wrote {path}")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="cardiocal", description=__doc__)
    parser.add_argument("--version", action="version", version=f"cardiocal {cardiocal.__version__}")
    commands = parser.add_subparsers(dest="command", required=True)

    synth = commands.add_parser("synth", help="write the digital-phantom data into data/raw/")
    synth.add_argument("--truth", default="data/truth/truth.yaml", help="truth model (the answer key)")
    synth.add_argument("--out", default="data/raw", help="raw-data folder to write")
    synth.add_argument("--stage", action="append", help="only this stage (repeatable); 'truth_run' (slow) recomputes the FE truth run")
    synth.add_argument("--seed", type=int, default=None, help="override the truth file's seed")
    synth.set_defaults(run=_synth)

    verify = commands.add_parser("verify", help="run solver verifications, write results/verification/*.json")
    verify.add_argument("name", nargs="*", help="verification names (default: all)")
    verify.add_argument("--out", default="results/verification")
    verify.set_defaults(run=_verify)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        args.run(args)
    except CardiocalError as error:
        print(f"cardiocal: error: {error}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
