"""BSDIR accuracy: registration error against the truth displacement as a function of tag spacing,
image noise, B-spline grid spacing and metric (Zhu 2014 section 5.2, the paper's reasons (a)
regularisation and (b) image quality for the BSDIR-FE difference).

The deformation is the truth run's (``data/truth/truth_run/case_A_slice.h5``, benchmarks may read
the truth): the slice is re-rendered as the digital phantom renders it (``cardiocal.synth.tagged``:
SPAMM grid in material coordinates, T1 fading 0.8 s, partial volume, Rician noise) with one setting
changed at a time from the shipped one, at the shipped frames (0, 0.05, ..., 0.95 s: the faded
references need the last frame, back at the reference shape), and registered frame-to-reference,
each frame warm-started from the previous one; errors at 0.4 s (the peak of E_zz). The tag grid
is periodic: a registration can only follow motion between frames
smaller than half the tag spacing (at 0.1 s frames the 6 mm grid aliases: 4.4 px RMSE). Printed per
setting at 0.4 s: displacement RMSE (pixels of 1.4 mm) over the wall pixels of the slice (thin RV
wall, apex and base included) and over the sector pixels, the error of the sector-mean E_zz and
E_rr (mean of |error| over sectors A and B; truth = in-plane Green strain of the truth
displacement on the same pixels), the truth's sector E_zz, E_rr for scale, and seconds per
registered frame.

    .venv/bin/python benchmarks/bsdir_accuracy.py          # full table: 9 rows of 8 registrations
    .venv/bin/python benchmarks/bsdir_accuracy.py --quick  # shipped and grid-spacing rows only
    .venv/bin/python benchmarks/bsdir_accuracy.py --docs   # full table into docs/strain.md (block
                                                           # bsdir:accuracy) and
                                                           # results/benchmarks/bsdir_accuracy.json

The registration settings are the workflow's (``config/config.yaml``, ``strain.bsdir``) with the
varied one changed.
"""

from __future__ import annotations

import argparse
import dataclasses
import time
from pathlib import Path

import numpy as np
import yaml

from cardiocal.imaging.registration import BsdirSettings, register_series
from cardiocal.imaging.strain import (
    green_strain_2d,
    long_axis_cylindrical,
    polygon_mask,
    sector_mean,
)
from cardiocal.imaging.tagged import TagSettings, render_tagged_frame
from cardiocal.synth.phantom import PhantomGeometry
from cardiocal.synth.tagged import (
    frame_times_s,
    in_plane_displacement,
    slice_grid,
    truth_on_grid,
)
from cardiocal.synth.truth_run import TRUTH_RUN_DIR

PEAK_S = 0.4  # the peak of E_zz, where the errors are taken


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--quick", action="store_true")
    parser.add_argument(
        "--docs",
        action="store_true",
        help="write the table into docs/strain.md and results/benchmarks/bsdir_accuracy.json",
    )
    args = parser.parse_args()
    config = yaml.safe_load(Path("config/config.yaml").read_text())
    shipped = BsdirSettings.from_config(config["strain"]["bsdir"])
    truth = yaml.safe_load(Path("data/truth/truth.yaml").read_text())
    spec = truth["tagged_slice"]
    axes, origin = np.asarray(spec["axes"], float), np.asarray(spec["origin_mm"], float)
    grid = slice_grid(spec)
    geometry = PhantomGeometry.from_truth(truth)
    slice_h5 = TRUTH_RUN_DIR / "case_A_slice.h5"
    field_at = in_plane_displacement(slice_h5, axes, origin)
    times_s = frame_times_s(spec)  # the shipped 50 ms frames: slower frames let tags alias (below)
    peak = int(np.argmin(np.abs(times_s - PEAK_S)))
    exact_u = truth_on_grid(slice_h5, grid, axes, origin, times_s[peak : peak + 1])[0, ..., :2]
    wall = np.all(np.isfinite(exact_u), axis=-1)
    exact = long_axis_cylindrical(green_strain_2d(exact_u, grid), grid)
    masks = {
        name: polygon_mask(grid, entry["polygon_mm"]) & np.isfinite(exact["Err"])
        for name, entry in spec["sectors"].items()
    }
    base_tags = TagSettings(**spec["tags"])
    base = {
        "tag_spacing_mm": base_tags.tag_spacing_mm,
        "noise_sd": base_tags.noise_sd,
        "grid_spacing_mm": shipped.grid_spacing_mm,
        "metric": shipped.metric,
    }
    studies = {
        "shipped": [None],
        "tag_spacing_mm": [4.0, 8.0],
        "noise_sd": [0.0, 0.05, 0.1],
        "grid_spacing_mm": [8.0, 16.0],
        "metric": ["correlation"],
    }
    if args.quick:
        studies = {"shipped": [None], "grid_spacing_mm": studies["grid_spacing_mm"]}

    def tissue(points):
        return geometry.regions(origin + points @ axes)["solid"]

    rows = []
    print(
        f"{'varied':>16} {'value':>11} | {'u RMSE px: wall':>15} {'sectors':>7} {'|dEzz|':>7} "
        f"{'|dErr|':>7} | {'Ezz':>6} {'Err':>6} | {'s/frame':>7}"
    )
    for name, values in studies.items():
        for value in values:
            setting = base if value is None else {**base, name: value}
            tags = dataclasses.replace(
                base_tags, tag_spacing_mm=setting["tag_spacing_mm"], noise_sd=setting["noise_sd"]
            )
            rng = np.random.default_rng(0)
            frames = np.stack(
                [render_tagged_frame(grid, t, field_at(t), tissue, tags, rng) for t in times_s]
            )
            start = time.perf_counter()
            settings = dataclasses.replace(
                shipped, grid_spacing_mm=setting["grid_spacing_mm"], metric=setting["metric"]
            )
            displacement = register_series(frames, grid, settings)
            seconds_per_frame = (time.perf_counter() - start) / (times_s.size - 1)
            squared = np.sum((displacement[peak] - exact_u) ** 2, axis=-1)
            rmse_px = {
                where: np.sqrt(np.mean(squared[mask])) / grid.spacing_mm[0]
                for where, mask in (
                    ("wall", wall),
                    ("sectors", np.any(list(masks.values()), axis=0)),
                )
            }
            measured = long_axis_cylindrical(green_strain_2d(displacement[peak], grid), grid)
            error = {
                c: np.mean(
                    [
                        abs(sector_mean(measured[c], m) - sector_mean(exact[c], m))
                        for m in masks.values()
                    ]
                )
                for c in ("Ezz", "Err")
            }
            scale = {
                c: np.mean([sector_mean(exact[c], m) for m in masks.values()])
                for c in ("Ezz", "Err")
            }
            rows.append(
                {
                    "varied": name,
                    "value": value,
                    "u_rmse_wall_px": rmse_px["wall"],
                    "u_rmse_sectors_px": rmse_px["sectors"],
                    "abs_dEzz": error["Ezz"],
                    "abs_dErr": error["Err"],
                    "s_per_frame": seconds_per_frame,
                }
            )
            print(
                (
                    f"{name:>16} {value!s:>11} | {rmse_px['wall']:15.3f} {rmse_px['sectors']:7.3f} "
                    f"{error['Ezz']:7.4f} {error['Err']:7.4f} | {scale['Ezz']:6.3f} "
                    f"{scale['Err']:6.3f} | {seconds_per_frame:7.2f}"
                ),
                flush=True,
            )

    if args.docs:
        from doc_blocks import write_block

        from cardiocal.io import Meta, write_json

        report = {"rows": rows, "truth": scale, "settings": dataclasses.asdict(shipped)}
        write_json(
            Path("results/benchmarks/bsdir_accuracy.json"),
            report,
            Meta(params={"quick": args.quick}),
        )
        write_block(Path("docs/strain.md"), "bsdir:accuracy", markdown(rows, base))


LABELS = {
    "tag_spacing_mm": "tags {:g} mm",
    "noise_sd": "noise {:g}",
    "grid_spacing_mm": "grid {:g} mm",
    "metric": "{} metric",
}


def markdown(rows: list[dict], base: dict) -> str:
    """The docs table of the rows (one a setting; ``base`` the shipped setting)."""
    lines = [
        "| setting | u RMSE wall | u RMSE sectors | abs dEzz | abs dErr | s/frame |",
        "|---|---|---|---|---|---|",
    ]
    for row in rows:
        label = (
            (
                f"shipped (tags {base['tag_spacing_mm']:g} mm, noise {base['noise_sd']:g}, grid "
                f"{base['grid_spacing_mm']:g} mm, {base['metric']})"
            )
            if row["value"] is None
            else LABELS[row["varied"]].format(row["value"])
        )
        lines.append(
            f"| {label} | {row['u_rmse_wall_px']:.2f} | {row['u_rmse_sectors_px']:.2f} | "
            f"{row['abs_dEzz']:.3f} | {row['abs_dErr']:.3f} | {row['s_per_frame']:.1f} |"
        )
    return "\n".join(lines)


if __name__ == "__main__":
    main()
