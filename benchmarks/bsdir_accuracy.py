"""BSDIR accuracy and speed: registration error against the truth displacement as a function of
tag spacing, image noise and B-spline grid spacing (Zhu 2014 section 5.2, reasons (a) and (b)).

The deformation is a long-axis-slice analogue of the phantom's: an axial stretch that grows
towards the apex (z < 0) with the matching incompressible radial contraction,
u_z = a z^2 / (2 L), u_r = -r a z / (2 L) (so E_zz varies along the slice: large, non-uniform
strain as near the apex), ramped over 6 frames. Prints one table row per setting: displacement
RMSE (pixels), mean absolute error of the sector-mean E_zz and E_rr, seconds per frame.

    .venv/bin/python benchmarks/bsdir_accuracy.py            # full study (~5 min on 2 cores)
    .venv/bin/python benchmarks/bsdir_accuracy.py --quick    # three rows
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from cardiocal.imaging.registration import BsdirSettings, register_series
from cardiocal.imaging.strain import green_strain_2d, long_axis_cylindrical, polygon_mask, sector_mean
from cardiocal.imaging.tagged import SliceGrid, TagSettings, render_tagged_frame

GRID = SliceGrid((90, 80), (1.0, 1.0), (-39.5, -84.5))  # c1 in [-40, 40] mm, z in [-85, 5] mm
LENGTH_MM = 70.0
FINAL_STRETCH_RATE = 0.35


def displacement_field(rate: float):
    def field(X: np.ndarray) -> np.ndarray:
        r, z = X[:, 0], X[:, 1]
        return np.stack([-r * rate * z / (2 * LENGTH_MM) * 0.5, rate * z**2 / (2 * LENGTH_MM)], axis=1)

    return field


def tissue(X: np.ndarray) -> np.ndarray:
    """A thick wall on both sides of the long axis (long-axis cut of a tube), z in [-70, 0]."""
    radius = np.abs(X[:, 0])
    return (radius > 12) & (radius < 30) & (X[:, 1] > -70) & (X[:, 1] < 0)


SECTORS = {"A": [[14, -45], [28, -45], [28, -25], [14, -25]], "B": [[-28, -45], [-14, -45], [-14, -25], [-28, -25]]}


def run(tag_spacing_mm: float, noise_sd: float, grid_spacing_mm: float, seed: int = 0) -> dict:
    rng = np.random.default_rng(seed)
    times = np.linspace(0.0, 0.5, 6)
    tags = TagSettings(tag_spacing_mm=tag_spacing_mm, noise_sd=noise_sd)
    frames = np.stack([render_tagged_frame(GRID, t, displacement_field(FINAL_STRETCH_RATE * t / times[-1]), tissue, tags, rng) for t in times])
    start = time.perf_counter()
    displacement = register_series(frames, GRID, BsdirSettings(grid_spacing_mm=grid_spacing_mm))
    seconds_per_frame = (time.perf_counter() - start) / (len(times) - 1)
    centres = GRID.pixel_centres_mm().reshape(-1, 2)
    truth = displacement_field(FINAL_STRETCH_RATE)(centres).reshape(GRID.shape + (2,))
    wall = tissue(centres).reshape(GRID.shape)
    rmse_px = float(np.sqrt(np.mean(np.sum((displacement[-1] - truth) ** 2, axis=-1)[wall])))
    measured = long_axis_cylindrical(green_strain_2d(displacement[-1], GRID), GRID)
    exact = long_axis_cylindrical(green_strain_2d(truth, GRID), GRID)
    errors = {c: [] for c in ("Ezz", "Err")}
    for polygon in SECTORS.values():
        mask = polygon_mask(GRID, polygon)
        for c in errors:
            errors[c].append(abs(sector_mean(measured[c], mask) - sector_mean(exact[c], mask)))
    peak = max(abs(sector_mean(exact["Ezz"], polygon_mask(GRID, p))) for p in SECTORS.values())
    return {"rmse_px": rmse_px, "ezz_err": float(np.mean(errors["Ezz"])), "err_err": float(np.mean(errors["Err"])), "ezz_true": peak, "s_per_frame": seconds_per_frame}


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--quick", action="store_true")
    args = parser.parse_args()
    base = {"tag_spacing_mm": 6.0, "noise_sd": 0.02, "grid_spacing_mm": 12.0}
    studies = {"tag_spacing_mm": [4.0, 6.0, 8.0], "noise_sd": [0.0, 0.02, 0.05, 0.1], "grid_spacing_mm": [6.0, 12.0, 24.0]}
    if args.quick:
        studies = {"grid_spacing_mm": [6.0, 12.0, 24.0]}
    print(f"{'varied':>16} {'value':>7} | {'disp RMSE px':>12} {'|dEzz| sector':>13} {'|dErr| sector':>13} {'Ezz true':>8} | {'s/frame':>7}")
    for name, values in studies.items():
        for value in values:
            row = run(**{**base, name: value})
            print(f"{name:>16} {value:7.3g} | {row['rmse_px']:12.3f} {row['ezz_err']:13.4f} {row['err_err']:13.4f} {row['ezz_true']:8.3f} | {row['s_per_frame']:7.2f}")


if __name__ == "__main__":
    main()
