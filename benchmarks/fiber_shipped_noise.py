r"""The shipped fibre muscle recorded again with other noise: do the stage's intervals hold its
truth, and do they spread as they say?

Run (after ``make run``, which writes the shipped result it compares with)::

    env -u OPENBLAS_CORETYPE -u OPENBLAS_L2_SIZE \
        .venv/bin/python benchmarks/fiber_shipped_noise.py --draws 8 --jobs 2 [--docs]

The shipped papillary truth (``papillary`` of data/truth/truth.yaml: the 1D fibre with a
preload-dependent relaxation, simulated on its own finer time step) is simulated once without
noise, as ``cardiocal synth`` does; each draw k adds the shipped noise SDs from the generator
seeded (truth seed, 2000 + k), is calibrated as rule ``calibrate_fiber`` does and analysed as rule
``discrepancy_fiber`` does (``config/config.yaml``). For each draw: the verdict, the fitted delay,
its noise-only and witness standard errors, its 95 % interval and whether it holds the truth (in
the candidate's linear form: ``discrepancy_shipped_table.equivalent_delay_s_per_strain``); then
the draws' mean against the truth (in their own standard error of the mean), their spread against
the mean stated standard errors, and the coverage. Writes
``results/benchmarks/fiber_shipped_noise.json``; ``--docs`` writes the table into
docs/discrepancy.md (block ``discrepancy:fiber_shipped_noise``). ``--from-json`` writes it from the
last run's JSON; ``--truth-time-step-s`` simulates the truth on another step (the docs are then
left alone).
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from functools import partial
from pathlib import Path

import numpy as np
import yaml
from discrepancy_shipped_table import equivalent_delay_s_per_strain

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "results" / "benchmarks" / "fiber_shipped_noise.json"
CANDIDATE = "preload_dependent_relaxation"
PARAMETER = "delay_s_per_strain"


def noise_free_recording(truth: dict):
    """The shipped truth's twitches without noise, on its own time grid."""
    from cardiocal.synth.papillary import simulate_truth
    from cardiocal.synth.papillary_effects import Recording

    protocol, simulation, _ = simulate_truth(truth)
    return Recording(
        protocol.preload_n,
        protocol.afterload_n,
        simulation.time_s,
        simulation.length_m,
        simulation.force_n,
    )


def one_draw(k: int, recording, truth: dict, config: dict, folder: Path, true: float) -> dict:
    """Draw ``k``: the recording with noise, calibrated and analysed as the workflow does; its
    interval judged against ``true``."""
    from cardiocal.discrepancy.fiber import FiberDiscrepancySettings, analyse_fiber
    from cardiocal.synth.papillary_effects import write_recording
    from tests.discrepancy.hidden_fiber import calibrated_data

    section = truth["papillary"]
    csv_path, yaml_path = write_recording(
        folder / f"draw{k}",
        recording,
        section["specimen"],
        section["noise"],
        float(section["sample_rate_hz"]),
        np.random.default_rng([int(truth["seed"]), 2000 + k]),
        f"shipped papillary truth, noise draw {k}",
    )
    started = time.perf_counter()
    data, calibrated = calibrated_data(csv_path, yaml_path, config)
    payload = analyse_fiber(
        data,
        calibrated.law,
        FiberDiscrepancySettings.from_config(config["discrepancy_fiber"], "config/config.yaml"),
    ).as_dict()
    row = {"draw": k, **delay_row(payload, true), "wall_s": time.perf_counter() - started}
    low, high = row["ci95"]
    print(
        f"draw {k}: {row['verdict']} {row['cause']}, delay {row['value']:.5f} "
        f"[{low:.5f}, {high:.5f}] covers {row['covers']} ({row['wall_s']:.0f} s)",
        flush=True,
    )
    return row


def delay_row(payload: dict, true: float) -> dict:
    """A discrepancy result's verdict and delay fit, with whether the interval holds ``true``."""
    entry = next(r for r in payload["ranking"] if r["name"] == CANDIDATE)
    parameter = next(p for p in entry["parameters"] if p["name"] == PARAMETER)
    low, high = parameter["ci95"]
    return {
        "verdict": payload["verdict"],
        "cause": payload["cause"],
        "value": parameter["value"],
        "noise_only_se": parameter["standard_error"],
        "witness_se": parameter["model_error_standard_error"],
        "ci95": [low, high],
        "covers": bool(low <= true <= high),
    }


def summary(rows: list[dict], true: float) -> dict:
    """The draws' mean against the truth and their spread against the stated errors."""
    values = np.array([r["value"] for r in rows])
    sem = float(values.std(ddof=1) / np.sqrt(values.size)) if values.size > 1 else float("nan")
    return {
        "truth": true,
        "mean": float(values.mean()),
        "mean_minus_truth": float(values.mean() - true),
        "standard_error_of_the_mean": sem,
        "spread_sd": float(values.std(ddof=1)) if values.size > 1 else float("nan"),
        "mean_noise_only_se": float(np.mean([r["noise_only_se"] for r in rows])),
        "mean_witness_se": float(np.mean([r["witness_se"] for r in rows])),
        "covered": int(sum(r["covers"] for r in rows)),
        "named": int(sum(r["cause"] == CANDIDATE for r in rows)),
        "draws": len(rows),
    }


def markdown(rows: list[dict], stats: dict, shipped: dict | None) -> str:
    """The docs block: a row a draw (the shipped recording first, if given), then the summary."""
    lines = [
        "| recording | verdict | delay (s per strain) | noise-only SE | witness SE | 95 % interval "
        "| holds the truth |",
        "|---|---|---|---|---|---|---|",
    ]
    for label, r in ([("shipped", shipped)] if shipped else []) + [
        (f"draw {r['draw']}", r) for r in rows
    ]:
        low, high = r["ci95"]
        lines.append(
            f"| {label} | `{r['verdict']}` | {r['value']:.5f} | {r['noise_only_se']:.2g} "
            f"| {r['witness_se']:.2g} | {low:.5f} to {high:.5f} "
            f"| {'yes' if r['covers'] else '**no**'} |"
        )
    sem = stats["standard_error_of_the_mean"]
    lines += [
        "",
        f"Truth {stats['truth']:.5f} (the equivalent, in the candidate's linear form, of the "
        "truth's clipped delay: discrepancy_shipped_table.equivalent_delay_s_per_strain). Over the "
        f"{stats['draws']} draws: mean {stats['mean']:.5f}, "
        f"{stats['mean_minus_truth']:+.5f} from the truth ({stats['mean_minus_truth'] / sem:+.1f} "
        f"standard errors of the mean); spread {stats['spread_sd']:.2g} against a mean stated "
        f"noise-only SE {stats['mean_noise_only_se']:.2g} and witness SE "
        f"{stats['mean_witness_se']:.2g}; the interval holds the truth in {stats['covered']}/"
        f"{stats['draws']}, the cause is named in {stats['named']}/{stats['draws']}.",
    ]
    return "\n".join(lines)


def shipped_row(config: dict, true: float) -> dict | None:
    """The workflow's own result on the shipped recording, as a row, if it is there."""
    from cardiocal.discrepancy.report_store import read_discrepancy

    path = ROOT / config["results_dir"] / "discrepancy" / "fiber.json"
    if not path.exists():
        return None
    return delay_row(read_discrepancy(path), true)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--draws", type=int, default=8, help="noise draws of the shipped muscle")
    parser.add_argument("--jobs", type=int, default=1, help="draws at once, one thread each")
    parser.add_argument("--docs", action="store_true", help="also write the docs table")
    parser.add_argument(
        "--truth-time-step-s",
        type=float,
        help=(
            "simulate the truth on this step instead of its own (papillary.simulation_time_step_s):"
            " is the stage's bias the truth's discretisation? Writes fiber_shipped_noise_dt.json"
        ),
    )
    parser.add_argument(
        "--from-json", action="store_true", help="run nothing: write the docs table from the JSON"
    )
    args = parser.parse_args()
    if args.from_json:
        from doc_blocks import write_block

        from cardiocal.io import read_json

        config = yaml.safe_load((ROOT / "config" / "config.yaml").read_text())
        truth = yaml.safe_load((ROOT / "data" / "truth" / "truth.yaml").read_text())
        true = equivalent_delay_s_per_strain(truth)[0]
        rows = [
            r | {"covers": bool(r["ci95"][0] <= true <= r["ci95"][1])}
            for r in read_json(OUT)["rows"]
        ]
        block = markdown(rows, summary(rows, true), shipped_row(config, true))
        write_block(ROOT / "docs" / "discrepancy.md", "discrepancy:fiber_shipped_noise", block)
        print(block)
        return
    for name in ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS"):
        os.environ[name] = "1"
    sys.path.insert(0, str(ROOT))
    config = yaml.safe_load((ROOT / "config" / "config.yaml").read_text())
    truth = yaml.safe_load((ROOT / "data" / "truth" / "truth.yaml").read_text())
    true = equivalent_delay_s_per_strain(truth)[0]
    out = OUT
    if args.truth_time_step_s:
        truth["papillary"]["simulation_time_step_s"] = args.truth_time_step_s
        out = OUT.with_name(f"{OUT.stem}_dt.json")
        args.docs = False
    started = time.perf_counter()
    recording = noise_free_recording(truth)
    with tempfile.TemporaryDirectory() as tmp:
        work = partial(
            one_draw, recording=recording, truth=truth, config=config, folder=Path(tmp), true=true
        )
        with ProcessPoolExecutor(args.jobs) as pool:
            rows = list(pool.map(work, range(args.draws)))
    stats = summary(rows, true)
    from cardiocal.io import Meta, write_json

    write_json(
        out,
        {"rows": rows, "summary": stats, "wall_s": time.perf_counter() - started},
        Meta(
            params={
                "draws": args.draws,
                "truth_time_step_s": truth["papillary"]["simulation_time_step_s"],
            }
        ),
    )
    block = markdown(rows, stats, shipped_row(config, true))
    print(block)
    if args.docs:
        from doc_blocks import write_block

        write_block(ROOT / "docs" / "discrepancy.md", "discrepancy:fiber_shipped_noise", block)


if __name__ == "__main__":
    main()
