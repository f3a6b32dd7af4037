"""Why BSDIR and the FE strains differ: the difference split into its parts with the truth run
(Zhu 2014 section 5.2 lists regularisation, image quality and "not the same material points").

For each case and sector, sector means over the frames of the shipped series of
  BSDIR     the workflow's registration (``results/strain/case_<X>.h5``, group ``bsdir``),
  truth-2D  the in-plane Green strain of the truth run's in-plane displacement (what an image of
            the slice shows: the digital phantom renders exactly this motion),
  truth-3D  the in-plane block of the truth run's 3D Green strain (the through-plane displacement
            u_y of the twist adds (d u_y / d c_a)(d u_y / d c_b) / 2),
  FE        the workflow's FE strain (group ``fe``: ``evaluate``'s Green strain in cylindrical
            components), and FE-FD: the same from the FE *displacement* sampled on the pixel grid
            and differentiated like the image (checks the FE sampling and the cylindrical
            transform),
and the RMSE over the frames of: registration = BSDIR - truth-2D, through-plane = truth-3D -
truth-2D, model = FE - truth-3D (the workflow's FE fixes the base, the truth rests it on an
elastic support), check = FE-FD - FE; and the registration's RMSE over the frames up to
``--early-s`` (0.6 s: later the tags have faded below half their depth). Values "at peak" are at
the frame of the largest |FE|.

Needs ``results/strain/case_<X>.h5`` and ``results/fe/case_<X>.h5`` (run the workflow first):

    .venv/bin/python benchmarks/bsdir_truth.py [--early-s 0.6]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import yaml
from scipy.interpolate import CubicSpline
from scipy.ndimage import binary_dilation

from cardiocal.fe import evaluate
from cardiocal.imaging.strain import green_strain_2d, long_axis_cylindrical, sector_mean
from cardiocal.imaging.strain_store import SectorStrains
from cardiocal.imaging.tagged import SliceGrid
from cardiocal.imaging.tagged_io import read_sectors, read_tagged_series
from cardiocal.mesh import load_phantom_mesh
from cardiocal.phantom.fe_store import PhantomCase
from cardiocal.phantom.sampling import locate_inside
from cardiocal.synth.tagged import truth_on_grid
from cardiocal.synth.truth_run import TRUTH_RUN_DIR

COMPONENTS = ("Err", "Ezz", "Erz")


def fe_displacement_on_grid(solution, series, near: np.ndarray, time_s: np.ndarray) -> np.ndarray:
    """FE displacement (frames, rows, cols, 3) at the reference pixel centres ``near`` (a mask) in
    (c1, c2, normal) components, NaN elsewhere and outside the mesh."""
    centres = series.grid.pixel_centres_mm()[near]
    points = (series.slice_origin_mm + centres @ series.slice_axes).T
    inside, location = locate_inside(solution, points)  # located once, not at every step
    frame = np.vstack([series.slice_axes, np.cross(*series.slice_axes)])
    per_step = np.stack(
        [
            evaluate(solution, points[:, inside], step=k, location=location).displacement_mm
            @ frame.T
            for k in range(solution.times.size)
        ]
    )
    values = np.full((time_s.size, centres.shape[0], 3), np.nan)
    values[:, inside] = CubicSpline(solution.times, per_step, axis=0)(time_s)
    out = np.full((time_s.size,) + series.grid.shape + (3,), np.nan)
    out[:, near] = values
    return out


def cylindrical(displacement: np.ndarray, grid: SliceGrid) -> dict[str, np.ndarray]:
    return long_axis_cylindrical(green_strain_2d(displacement, grid), grid)


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument(
        "--early-s",
        type=float,
        default=0.6,
        help="the registration's RMSE is also given over the frames up to this time (s)",
    )
    args = parser.parse_args()
    config = yaml.safe_load(Path("config/config.yaml").read_text())
    results, raw = Path(config["results_dir"]), Path(config["data_dir"])
    mesh, _ = load_phantom_mesh(results / "mesh" / "phantom.h5")
    print(
        f"{'case':>4} {'sector':>6} {'comp':>4} | at peak: {'BSDIR':>6} {'truth2D':>7} "
        f"{'truth3D':>7} {'FE':>6} {'FE-FD':>6} | RMSE: {'registr.':>8} {'through':>7} "
        f"{'model':>6} {'check':>6} {'registr. early':>14}"
    )
    for case in ("A", "B"):
        series = read_tagged_series(raw / config["cases"][case]["tagged"])
        sectors = read_sectors(raw / config["strain"]["sectors"], series.grid)
        time_s = series.frame_time_s
        truth = truth_on_grid(
            TRUTH_RUN_DIR / f"case_{case}_slice.h5",
            series.grid,
            series.slice_axes,
            series.slice_origin_mm,
            time_s,
        )
        fe_h5 = results / "fe" / f"case_{case}.h5"
        solution = PhantomCase.read(fe_h5, states=True).states.solution(
            mesh, config["phantom_fe"]["shear_modulus_kpa"], fe_h5
        )
        fields = {
            "truth2D": cylindrical(truth[..., :2], series.grid),
            "truth3D": cylindrical(truth, series.grid),
            "FE-FD": cylindrical(
                fe_displacement_on_grid(
                    solution,
                    series,
                    binary_dilation(np.any(list(sectors.values()), axis=0), iterations=2),
                    time_s,
                ),
                series.grid,
            ),
        }
        strains = SectorStrains.read(results / "strain" / f"case_{case}.h5")
        stored = {"bsdir": strains.bsdir, "fe": strains.fe}
        for name, mask in sectors.items():
            defined = (
                mask
                & np.all(np.isfinite(fields["truth3D"]["Err"]), axis=0)
                & np.all(np.isfinite(fields["FE-FD"]["Err"]), axis=0)
            )
            for c in COMPONENTS:
                curves = {"BSDIR": stored["bsdir"][name][c], "FE": stored["fe"][name][c]} | {
                    key: sector_mean(field[c], defined) for key, field in fields.items()
                }
                peak = np.argmax(np.abs(curves["FE"]))

                def rmse(a, b, frames=slice(None), curves=curves):
                    return np.sqrt(np.mean((curves[a][frames] - curves[b][frames]) ** 2))

                at_peak = " ".join(
                    f"{curves[key][peak]:+{width}.3f}"
                    for key, width in (
                        ("BSDIR", 6),
                        ("truth2D", 7),
                        ("truth3D", 7),
                        ("FE", 6),
                        ("FE-FD", 6),
                    )
                )
                print(
                    (
                        f"{case:>4} {name:>6} {c:>4} | at peak: {at_peak} | RMSE: "
                        f"{rmse('BSDIR', 'truth2D'):8.3f} {rmse('truth3D', 'truth2D'):7.3f} "
                        f"{rmse('FE', 'truth3D'):6.3f} {rmse('FE-FD', 'FE'):6.3f} "
                        f"{rmse('BSDIR', 'truth2D', time_s <= args.early_s + 1e-9):14.3f}"
                    ),
                    flush=True,
                )


if __name__ == "__main__":
    main()
