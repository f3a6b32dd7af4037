"""The registration's sector-strain error over noise draws: is the shipped series' error typical?

Run (benchmarks may read the truth; one registration at a time a job, one metric thread)::

    env -u OPENBLAS_CORETYPE -u OPENBLAS_L2_SIZE \\
        .venv/bin/python benchmarks/bsdir_noise_draws.py --draws 6 --jobs 2 \\
        [--grid-shifts 0] [--grid-spacing-mm 16 12] [--fading none --metric mattes] [--docs]
    .venv/bin/python benchmarks/bsdir_noise_draws.py --from-json --docs   # table from the record

Each draw k renders both cases' tagged series again from the truth run's slice motion with
``cardiocal synth``'s own renderer (``cardiocal.synth.tagged.render_series``: the same tags,
fading, partial volume and Rician noise, the generator seeded (k, 100 + case index) where the
shipped series has the truth seed), and registers it with the workflow's ``strain.bsdir`` settings
(``--grid-shifts`` replaces the control-grid placements, ``--grid-spacing-mm`` the control-point
spacing along c1, across the wall, and c2, ``--fading`` and ``--metric`` the fading model and
the metric). For each draw, case and sector: the RMSE over the frames of the sector means of Err,
Ezz and Erz against the truth's in-plane Green strain on the same pixels (as ``bsdir_truth.py``),
over the whole cycle and up to ``--early-s``, and the RMS over the frames of the sector pixels'
displacement error in pixels. Writes
``results/benchmarks/bsdir_noise_draws.json`` (one entry a grid spacing, set of placements,
fading model and metric, replaced when rerun);
``--docs`` writes every entry's summary into docs/strain.md (block ``strain:noise_draws``).
"""

from __future__ import annotations

import argparse
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import replace
from functools import cache, partial
from pathlib import Path

import numpy as np
import yaml

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "results" / "benchmarks" / "bsdir_noise_draws.json"
COMPONENTS = ("Err", "Ezz", "Erz")


@cache
def case_truth(case: str) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """The truth's in-plane displacement (frames, rows, cols, 2) in mm at the tagged frames and its
    Green strain in long-axis cylindrical components: the same for every draw, so once a process."""
    from cardiocal.imaging.strain import green_strain_2d, long_axis_cylindrical
    from cardiocal.synth.tagged import frame_times_s, slice_grid, truth_on_grid
    from cardiocal.synth.truth_run import TRUTH_RUN_DIR

    spec = yaml.safe_load((ROOT / "data" / "truth" / "truth.yaml").read_text())["tagged_slice"]
    grid = slice_grid(spec)
    exact = truth_on_grid(
        TRUTH_RUN_DIR / f"case_{case}_slice.h5",
        grid,
        np.asarray(spec["axes"], float),
        np.asarray(spec["origin_mm"], float),
        frame_times_s(spec),
    )[..., :2]
    return exact, long_axis_cylindrical(green_strain_2d(exact, grid), grid)


def draw_rows(
    draw: int,
    shifts: tuple[float, ...],
    spacing_mm: tuple[float, float],
    fading: str,
    metric: str,
    early_s: float,
) -> list[dict]:
    """The rows of one noise draw: a case and sector each (module docstring)."""
    from cardiocal.imaging.registration import BsdirSettings, register_series
    from cardiocal.imaging.strain import green_strain_2d, long_axis_cylindrical, sector_mean
    from cardiocal.imaging.tagged_io import read_sectors
    from cardiocal.synth.tagged import frame_times_s, render_series, slice_grid

    config = yaml.safe_load((ROOT / "config" / "config.yaml").read_text())
    truth = yaml.safe_load((ROOT / "data" / "truth" / "truth.yaml").read_text())
    grid = slice_grid(truth["tagged_slice"])
    sectors = read_sectors(ROOT / config["data_dir"] / config["strain"]["sectors"], grid)
    settings = replace(
        BsdirSettings.from_config(config["strain"]["bsdir"]),
        grid_shifts=shifts,
        grid_spacing_mm=spacing_mm,
        fading=fading,
        metric=metric,
    )
    early = frame_times_s(truth["tagged_slice"]) <= early_s + 1e-9
    rows = []
    for case in sorted(truth["apex_motion"]["cases"]):
        frames = render_series(truth, case, draw)
        start = time.perf_counter()
        measured = register_series(frames.astype(float), grid, settings)
        seconds = time.perf_counter() - start
        exact, true = case_truth(case)
        strain = long_axis_cylindrical(green_strain_2d(measured, grid), grid)
        for name, mask in sectors.items():
            defined = mask & np.all(np.isfinite(true["Err"]), axis=0)
            error_px = (measured[:, defined] - exact[:, defined]) / grid.spacing_mm[0]
            row = {
                "draw": draw,
                "case": case,
                "sector": name,
                "registration_s": seconds,
                "displacement_rms_px": float(np.sqrt(np.mean(np.sum(error_px**2, axis=-1)))),
            }
            for c in COMPONENTS:
                difference = sector_mean(strain[c], mask) - sector_mean(true[c], defined)
                row[c] = float(np.sqrt(np.mean(difference**2)))
                row[f"{c}_early"] = float(np.sqrt(np.mean(difference[early] ** 2)))
            rows.append(row)
    return rows


def summary(rows: list[dict], target: float) -> dict:
    """Per component: the median and largest RMSE over draws, cases and sectors, and how many meet
    ``target``; the same for Err up to the early time; the median sector displacement error and
    registration time."""
    out: dict = {"count": len(rows)}
    for key in COMPONENTS + ("Err_early",):
        values = np.array([r[key] for r in rows])
        out[key] = {
            "median": float(np.median(values)),
            "max": float(values.max()),
            "meets": int(np.sum(values <= target)),
        }
    out["displacement_rms_px"] = float(np.median([r["displacement_rms_px"] for r in rows]))
    out["registration_s"] = float(np.median([r["registration_s"] for r in rows]))
    return out


def markdown(entries: list[dict]) -> str:
    """The docs block: a row per control grid (spacing and placements), then each against the
    first."""
    lines = [
        "| fading model, metric | control points c1 x c2 (mm) | grid placements "
        "| series (draws x cases x sectors) "
        "| Err median / largest (meets "
        f"{entries[0]['target']:g}) | Err up to 0.6 s | Ezz | Erz | sector displacement RMS (px) "
        "| s a series |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for entry in entries:
        s = summary(entry["rows"], entry["target"])

        def cell(key: str, s=s) -> str:
            return f"{s[key]['median']:.3f} / {s[key]['max']:.3f} ({s[key]['meets']}/{s['count']})"

        lines.append(
            f"| {fading(entry)}, {metric(entry)} | {grid(entry)} "
            f"| {', '.join(f'{x:g}' for x in entry['grid_shifts'])} | {s['count']} "
            f"| {cell('Err')} | {cell('Err_early')} | {cell('Ezz')} | {cell('Erz')} "
            f"| {s['displacement_rms_px']:.3f} | {s['registration_s']:.0f} |"
        )
    draws = sorted({r["draw"] for e in entries for r in e["rows"]})
    lines += [
        "",
        f"Noise draws {draws[0]}-{draws[-1]} of both cases, sectors A and B; the RMSE over the "
        "frames of each sector mean against the truth's in-plane strain, its median and largest "
        "over the series and how many meet the target.",
    ]
    first = entries[0]
    for entry in entries[1:]:
        lines.append(
            f"{described(entry)} against {described(first)}, series by series: "
            + "; ".join(
                f"{label} lower in {lower}/{total} (median change {change:+.4f})"
                for label, (lower, total, change) in paired(first["rows"], entry["rows"]).items()
            )
            + "."
        )
    return "\n".join(lines)


def grid(entry: dict) -> str:
    return " x ".join(f"{x:g}" for x in entry["grid_spacing_mm"])


def fading(entry: dict) -> str:
    return entry.get("fading", "none")


def metric(entry: dict) -> str:
    return entry.get("metric", "mattes")


def described(entry: dict) -> str:
    return (
        f"{grid(entry)} mm, placements {', '.join(f'{x:g}' for x in entry['grid_shifts'])}, "
        f"fading {fading(entry)}, {metric(entry)}"
    )


def paired(before: list[dict], after: list[dict]) -> dict[str, tuple[int, int, float]]:
    """Per component (and Err up to the early time): in how many of the series both runs share the
    RMSE is lower after, and the median change."""

    def key(row: dict) -> tuple:
        return row["draw"], row["case"], row["sector"]

    earlier = {key(row): row for row in before}
    shared = [(earlier[key(row)], row) for row in after if key(row) in earlier]
    out = {}
    for c in COMPONENTS + ("Err_early",):
        change = np.array([b[c] - a[c] for a, b in shared])
        label = "Err up to the early time" if c == "Err_early" else c
        out[label] = (int(np.sum(change < 0)), change.size, float(np.median(change)))
    return out


def spacing_pair_mm(given: list[float] | None) -> tuple[float, float]:
    """The control-point spacing along (c1, c2): ``given`` (one number or two), else the
    config's ``strain.bsdir.grid_spacing_mm``."""
    config = yaml.safe_load((ROOT / "config" / "config.yaml").read_text())
    spacing = given or config["strain"]["bsdir"]["grid_spacing_mm"]
    c1, c2 = np.broadcast_to(np.asarray(spacing, float), 2)
    return float(c1), float(c2)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--draws", type=int, default=6, help="noise draws (seeds 1, 2, ...)")
    parser.add_argument("--jobs", type=int, default=1, help="draws at once, one thread each")
    parser.add_argument(
        "--grid-shifts",
        type=float,
        nargs="+",
        help="control-grid placements, fractions of its spacing (default: the config's)",
    )
    parser.add_argument(
        "--grid-spacing-mm",
        type=float,
        nargs="+",
        help="control-point spacing along c1 and c2, or one for both (default: the config's)",
    )
    parser.add_argument(
        "--fading", choices=["none", "last_frame"], help="the fading model (default: the config's)"
    )
    parser.add_argument(
        "--metric",
        choices=["mattes", "mean_squares", "correlation"],
        help="the registration metric (default: the config's)",
    )
    parser.add_argument("--early-s", type=float, default=0.6, help="Err RMSE also up to this time")
    parser.add_argument("--target", type=float, default=0.02, help="the strain RMSE target")
    parser.add_argument("--docs", action="store_true", help="write the docs table")
    parser.add_argument(
        "--from-json",
        action="store_true",
        help="write the docs table from the record, running nothing",
    )
    args = parser.parse_args()
    if args.from_json:
        publish_record(args.docs)
        return
    config = yaml.safe_load((ROOT / "config" / "config.yaml").read_text())
    shifts = tuple(args.grid_shifts or config["strain"]["bsdir"]["grid_shifts"])
    spacing = spacing_pair_mm(args.grid_spacing_mm)
    fading_model = args.fading or config["strain"]["bsdir"]["fading"]
    metric_name = args.metric or config["strain"]["bsdir"]["metric"]
    work = partial(
        draw_rows,
        shifts=shifts,
        spacing_mm=spacing,
        fading=fading_model,
        metric=metric_name,
        early_s=args.early_s,
    )
    draws = range(1, args.draws + 1)
    with ProcessPoolExecutor(args.jobs) as pool:
        rows = [row for chunk in pool.map(work, draws) for row in chunk]
    from json_record import add_to_record

    entry = {
        "grid_spacing_mm": list(spacing),
        "grid_shifts": list(shifts),
        "fading": fading_model,
        "metric": metric_name,
        "target": args.target,
        "rows": rows,
    }
    add_to_record(
        OUT,
        entry,
        key=lambda e: (
            tuple(e["grid_spacing_mm"]),
            tuple(e["grid_shifts"]),
            fading(e),
            metric(e),
        ),
    )
    for row in rows:
        print(
            f"draw {row['draw']} case {row['case']} sector {row['sector']}: "
            + ", ".join(f"{c} {row[c]:.3f}" for c in COMPONENTS)
            + f", Err to {args.early_s:g} s {row['Err_early']:.3f}"
        )
    publish_record(args.docs)


def publish_record(docs: bool) -> None:
    """Print the record's table (the config's grid spacing with the fewest placements first); with
    ``docs`` also write it."""
    import json

    from doc_blocks import publish

    shipped = list(spacing_pair_mm(None))
    entries = sorted(
        json.loads(OUT.read_text()),
        key=lambda e: (
            fading(e) != "none",
            e["grid_spacing_mm"] != shipped,
            len(e["grid_shifts"]),
            e["grid_spacing_mm"],
        ),
    )
    publish(ROOT / "docs" / "strain.md", "strain:noise_draws", markdown(entries), not docs)


if __name__ == "__main__":
    main()
