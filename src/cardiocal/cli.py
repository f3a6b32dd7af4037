"""The ``cardiocal`` command: synthesize the digital-phantom data, run verifications,
print the version."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable
from pathlib import Path

import yaml

import cardiocal
from cardiocal.errors import CardiocalError, InputError


def _synth(args: argparse.Namespace) -> None:
    from cardiocal import synth
    from cardiocal.io.manifest import write_staged

    truth_path = Path(args.truth)
    if not truth_path.is_file():
        raise InputError(truth_path, None, "file not found (the truth model, --truth)")
    truth = yaml.safe_load(truth_path.read_text())
    stages = args.stage or list(synth.SYNTHESIZERS)
    unknown = [
        stage
        for stage in stages
        if stage not in synth.SYNTHESIZERS and stage not in synth.EXPENSIVE
    ]
    if unknown:
        known = ", ".join([*synth.SYNTHESIZERS, *(f"{name} (slow)" for name in synth.EXPENSIVE)])
        raise CardiocalError(
            f"unknown synth stage {unknown[0]!r}; known: {known}; nothing was written"
        )
    seed = int(truth.get("seed", 0)) if args.seed is None else args.seed
    truth_run_dir = truth_path.resolve().parent / "truth_run"
    for stage in stages:
        write = synth.load(stage)
        if stage in synth.EXPENSIVE:  # the answer key next to the truth file, not a user's folder
            done = [(path, "wrote") for path in write(truth, Path(args.out), seed, truth_run_dir)]
        else:

            def produce(staging: Path, write: synth.Synthesizer = write) -> list[Path]:
                return write(truth, staging, seed, truth_run_dir)

            done = write_staged(Path(args.out), produce, args.force, "cardiocal synth")
        for path, action in done:
            print(f"[{stage}] {action} {path}")


def _verify(args: argparse.Namespace) -> None:
    from cardiocal.io.manifest import write_staged
    from cardiocal.verification import verify

    names = args.name or list(verify.VERIFICATIONS)
    unknown = [name for name in names if name not in verify.VERIFICATIONS]
    if unknown:
        raise CardiocalError(
            f"unknown verification {unknown[0]!r}; "
            f"known: {', '.join(verify.VERIFICATIONS)}; nothing was written"
        )
    for name in names:

        def produce(
            staging: Path, run: Callable[[Path], Path] = verify.VERIFICATIONS[name]
        ) -> list[Path]:
            return [run(staging)]

        for path, action in write_staged(Path(args.out), produce, args.force, "cardiocal verify"):
            print(f"[verify {name}] {action} {path}")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="cardiocal", description=__doc__)
    parser.add_argument("--version", action="version", version=f"cardiocal {cardiocal.__version__}")
    commands = parser.add_subparsers(dest="command", required=True)

    synth = commands.add_parser("synth", help="write the digital-phantom data into data/raw/")
    synth.add_argument(
        "--truth", default="data/truth/truth.yaml", help="truth model (the answer key)"
    )
    synth.add_argument("--out", default="data/raw", help="raw-data folder to write")
    synth.add_argument(
        "--stage",
        action="append",
        help="only this stage (repeatable); 'truth_run' (slow) recomputes the FE truth run",
    )
    synth.add_argument("--seed", type=int, default=None, help="override the truth file's seed")
    synth.add_argument(
        "--force",
        action="store_true",
        help="replace files in --out that synth did not write (or that were edited since)",
    )
    synth.set_defaults(run=_synth)

    verify = commands.add_parser(
        "verify", help="run solver verifications, write results/verification/*.json"
    )
    verify.add_argument("name", nargs="*", help="verification names (default: all)")
    verify.add_argument("--out", default="results/verification")
    verify.add_argument(
        "--force",
        action="store_true",
        help="replace files in --out that verify did not write (or that were edited since)",
    )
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
