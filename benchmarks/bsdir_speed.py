"""BSDIR speed and the optimizer's stopping rule: time per registered frame and per series of the
shipped tagged series (Zhu 2014 section 5.2), with the workflow's settings (``config/config.yaml``,
``strain.bsdir``) at each ``--convergence-minimum`` asked for, and the accuracy that buys.

Prints, per case and stopping value: frames registered, wall-clock seconds per series and per
frame, process CPU seconds (ITK threads included), and against the truth run's in-plane
displacement of the slice (benchmarks may read the truth): the displacement RMSE in pixels over the
sector pixels up to 0.4 s and over all frames, and the RMS over frames and the two sectors of the
sector-mean Ezz and Err errors (all frames). Writes ``results/benchmarks/bsdir_speed.json``.

    # cases A and B at the config's value
    .venv/bin/python benchmarks/bsdir_speed.py
    # the stopping rule's study
    .venv/bin/python benchmarks/bsdir_speed.py --convergence-minimum 1e-6 1e-4 --docs

``--docs`` also writes the table into docs/strain.md (block ``strain:speed``); ``--from-json``
writes it from the last run's JSON and runs nothing.
"""

from __future__ import annotations

import argparse
import dataclasses
import time
from pathlib import Path

import numpy as np
import yaml

from cardiocal.imaging.registration import BsdirSettings, register_series
from cardiocal.imaging.strain import green_strain_2d, long_axis_cylindrical, sector_mean
from cardiocal.imaging.tagged_io import read_sectors, read_tagged_series
from cardiocal.io import Meta, read_json, write_json
from cardiocal.synth.tagged import truth_on_grid
from cardiocal.synth.truth_run import TRUTH_RUN_DIR

ROOT = Path(__file__).resolve().parents[1]
JSON = ROOT / "results" / "benchmarks" / "bsdir_speed.json"

PEAK_S = 0.4  # the peak of E_zz


def truth_of(series, sectors: dict[str, np.ndarray], case: str) -> tuple[np.ndarray, dict, dict]:
    """The truth run's in-plane displacement of the slice on the series' grid, its strain, and the
    sector masks where that strain is defined."""
    truth = truth_on_grid(
        TRUTH_RUN_DIR / f"case_{case}_slice.h5",
        series.grid,
        series.slice_axes,
        series.slice_origin_mm,
        series.frame_time_s,
    )[..., :2]
    exact = long_axis_cylindrical(green_strain_2d(truth, series.grid), series.grid)
    return (
        truth,
        exact,
        {name: mask & np.all(np.isfinite(exact["Err"]), axis=0) for name, mask in sectors.items()},
    )


def accuracy(
    displacement: np.ndarray, series, truth: np.ndarray, exact: dict, masks: dict[str, np.ndarray]
) -> dict[str, float]:
    """Errors of a registered series against the truth (module docstring; :func:`truth_of`)."""
    pixels = np.any(list(masks.values()), axis=0)
    measured = long_axis_cylindrical(green_strain_2d(displacement, series.grid), series.grid)
    error_px = np.linalg.norm(displacement - truth, axis=-1)[:, pixels] / series.grid.spacing_mm[0]
    to_peak = series.frame_time_s <= PEAK_S + 1e-9
    out = {
        "u_rmse_px_to_peak": float(np.sqrt(np.mean(error_px[to_peak][1:] ** 2))),
        "u_rmse_px": float(np.sqrt(np.mean(error_px[1:] ** 2))),
    }
    for c in ("Ezz", "Err"):
        errors = [
            sector_mean(measured[c][k], m) - sector_mean(exact[c][k], m)
            for m in masks.values()
            for k in range(displacement.shape[0])
        ]
        out[f"{c}_error_rms"] = float(np.sqrt(np.mean(np.square(errors))))
    return out


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--cases", nargs="+", default=["A", "B"])
    parser.add_argument(
        "--convergence-minimum",
        nargs="+",
        type=float,
        default=None,
        help="stopping values (default: the config's)",
    )
    parser.add_argument(
        "--docs", action="store_true", help="also write the table into docs/strain.md"
    )
    parser.add_argument(
        "--from-json",
        action="store_true",
        help=f"run nothing: write the docs table from {JSON.relative_to(ROOT)}",
    )
    args = parser.parse_args()
    if args.from_json:
        from doc_blocks import write_block

        write_block(ROOT / "docs" / "strain.md", "strain:speed", markdown(read_json(JSON)["rows"]))
        return
    config = yaml.safe_load(Path("config/config.yaml").read_text())
    settings = BsdirSettings.from_config(config["strain"]["bsdir"])
    print(f"settings: {settings}")
    print(
        f"{'case':>4} {'stop':>7} {'frames':>6} {'pixels':>9} | {'s/series':>8} {'s/frame':>7} "
        f"{'CPU s':>7} | {'u px to 0.4 s':>13} {'all':>6} {'Ezz err':>7} {'Err err':>7}"
    )
    rows = []
    for case in args.cases:
        series = read_tagged_series(Path(config["data_dir"]) / config["cases"][case]["tagged"])
        truth = truth_of(
            series,
            read_sectors(Path(config["data_dir"]) / config["strain"]["sectors"], series.grid),
            case,
        )
        for stop in args.convergence_minimum or [settings.convergence_minimum]:
            wall, cpu = time.perf_counter(), time.process_time()
            displacement = register_series(
                series.frames, series.grid, dataclasses.replace(settings, convergence_minimum=stop)
            )
            wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
            registered = series.frames.shape[0] - 1
            rows.append(
                {
                    "case": case,
                    "convergence_minimum": stop,
                    "frames": registered,
                    "wall_s": wall,
                    "cpu_s": cpu,
                    **accuracy(displacement, series, *truth),
                }
            )
            r = rows[-1]
            print(
                (
                    f"{case:>4} {stop:7.0e} {registered:6d} "
                    f"{'x'.join(map(str, series.grid.shape)):>9} | {wall:8.1f} "
                    f"{wall / registered:7.2f} {cpu:7.1f} | {r['u_rmse_px_to_peak']:13.3f} "
                    f"{r['u_rmse_px']:6.3f} {r['Ezz_error_rms']:7.4f} {r['Err_error_rms']:7.4f}"
                ),
                flush=True,
            )
    write_json(
        JSON,
        {"rows": rows},
        Meta(params={"settings": dataclasses.asdict(settings)}),
    )
    if args.docs:
        from doc_blocks import write_block

        write_block(ROOT / "docs" / "strain.md", "strain:speed", markdown(rows))


def markdown(rows: list[dict]) -> str:
    """The docs table of the rows: a case and stopping value each."""
    lines = [
        "| case | stop | s a series | u RMSE px, to 0.4 s | u RMSE px, all frames "
        "| Ezz error RMS | Err error RMS |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        lines.append(
            f"| {r['case']} | {r['convergence_minimum']:.0e} | {r['wall_s']:.1f} "
            f"| {r['u_rmse_px_to_peak']:.3f} | {r['u_rmse_px']:.3f} | {r['Ezz_error_rms']:.3f} "
            f"| {r['Err_error_rms']:.3f} |"
        )
    changes = []
    for case in dict.fromkeys(r["case"] for r in rows):
        runs = sorted(
            (r for r in rows if r["case"] == case), key=lambda r: r["convergence_minimum"]
        )
        if len(runs) > 1:
            tight, loose = runs[0], runs[-1]
            changes.append(
                f"case {case}, {loose['convergence_minimum']:.0e} against "
                f"{tight['convergence_minimum']:.0e}: {loose['wall_s'] / tight['wall_s']:.2f} of "
                "the time, u RMSE to 0.4 s "
                f"{loose['u_rmse_px_to_peak'] - tight['u_rmse_px_to_peak']:+.3f} px, all frames "
                f"{loose['u_rmse_px'] - tight['u_rmse_px']:+.3f} px, Ezz error "
                f"{loose['Ezz_error_rms'] - tight['Ezz_error_rms']:+.3f}, Err error "
                f"{loose['Err_error_rms'] - tight['Err_error_rms']:+.3f}"
            )
    if changes:
        lines += ["", "The earlier stop: " + "; ".join(changes) + "."]
    return "\n".join(lines)


if __name__ == "__main__":
    main()
