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

    .venv/bin/python benchmarks/bsdir_truth.py [--early-s 0.6] [--docs]

``--docs`` writes the table into docs/strain.md (block ``strain:truth``) and
``results/benchmarks/bsdir_truth.json``.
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
from cardiocal.io import Meta, write_json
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
    points = series.phantom_points_mm(centres)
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


def rows(config: dict, early_s: float) -> list[dict]:
    """One row a case, sector and component: the curves' values at the peak frame and the RMSE over
    the frames of each part of the BSDIR-FE difference (module docstring)."""
    results, raw = Path(config["results_dir"]), Path(config["data_dir"])
    mesh, _ = load_phantom_mesh(results / "mesh" / "phantom.h5")
    out = []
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
        early = time_s <= early_s + 1e-9
        for name, mask in sectors.items():
            defined = (
                mask
                & np.all(np.isfinite(fields["truth3D"]["Err"]), axis=0)
                & np.all(np.isfinite(fields["FE-FD"]["Err"]), axis=0)
            )
            for c in COMPONENTS:
                curves = {"BSDIR": strains.bsdir[name][c], "FE": strains.fe[name][c]} | {
                    key: sector_mean(field[c], defined) for key, field in fields.items()
                }
                peak = int(np.argmax(np.abs(curves["FE"])))

                def rmse(a, b, frames=slice(None), curves=curves):
                    return float(np.sqrt(np.mean((curves[a][frames] - curves[b][frames]) ** 2)))

                out.append(
                    {
                        "case": case,
                        "sector": name,
                        "component": c,
                        "at_peak": {key: float(curve[peak]) for key, curve in curves.items()},
                        "rmse": {
                            "registration": rmse("BSDIR", "truth2D"),
                            "through_plane": rmse("truth3D", "truth2D"),
                            "model": rmse("FE", "truth3D"),
                            "check": rmse("FE-FD", "FE"),
                            "registration_early": rmse("BSDIR", "truth2D", early),
                        },
                    }
                )
    return out


def printed(rows: list[dict]) -> str:
    """The full table of :func:`rows`, one line a row."""
    lines = [
        f"{'case':>4} {'sector':>6} {'comp':>4} | at peak: {'BSDIR':>6} {'truth2D':>7} "
        f"{'truth3D':>7} {'FE':>6} {'FE-FD':>6} | RMSE: {'registr.':>8} {'through':>7} "
        f"{'model':>6} {'check':>6} {'registr. early':>14}"
    ]
    for row in rows:
        peak, r = row["at_peak"], row["rmse"]
        lines.append(
            f"{row['case']:>4} {row['sector']:>6} {row['component']:>4} | at peak: "
            f"{peak['BSDIR']:+6.3f} {peak['truth2D']:+7.3f} {peak['truth3D']:+7.3f} "
            f"{peak['FE']:+6.3f} {peak['FE-FD']:+6.3f} | RMSE: {r['registration']:8.3f} "
            f"{r['through_plane']:7.3f} {r['model']:6.3f} {r['check']:6.3f} "
            f"{r['registration_early']:14.3f}"
        )
    return "\n".join(lines)


def _span(values: list[float]) -> str:
    low, high = min(values), max(values)
    return f"{high:.3f}" if f"{low:.3f}" == f"{high:.3f}" else f"{low:.3f}-{high:.3f}"


def markdown(rows: list[dict], early_s: float, target: float) -> str:
    """The docs block: the parts that are not the registration as ranges, then the registration's
    RMSE a case and sector, marked where it exceeds ``target``."""
    parts = {
        part: {c: [r["rmse"][part] for r in rows if r["component"] == c] for c in COMPONENTS}
        for part in ("through_plane", "check", "model")
    }
    ranges = {
        part: ", ".join(f"{c} {_span(v)}" for c, v in by_component.items())
        for part, by_component in parts.items()
    }
    lines = [
        "RMSE over the frames of each part of the difference: through-plane motion "
        f"{ranges['through_plane']}; the FE sampling check {ranges['check']}; the model (FE "
        f"against the truth) {ranges['model']}. The registration against the truth's in-plane "
        f"strain (* above the target of {target:g}):",
        "",
        f"| case | sector | Err | Ezz | Erz | Err up to {early_s:g} s "
        "| at the peak frame: BSDIR / truth Err, Ezz |",
        "|---|---|---|---|---|---|---|",
    ]
    keyed = {(r["case"], r["sector"], r["component"]): r for r in rows}
    for case, sector in dict.fromkeys((r["case"], r["sector"]) for r in rows):
        cells = []
        for c in COMPONENTS:
            value = keyed[case, sector, c]["rmse"]["registration"]
            cells.append(f"{value:.3f}{' *' if value > target else ''}")
        err, ezz = keyed[case, sector, "Err"], keyed[case, sector, "Ezz"]
        early = err["rmse"]["registration_early"]
        peak = (
            f"{err['at_peak']['BSDIR']:+.3f} / {err['at_peak']['truth2D']:+.3f}, "
            f"{ezz['at_peak']['BSDIR']:+.3f} / {ezz['at_peak']['truth2D']:+.3f}"
        )
        lines.append(
            f"| {case} | {sector} | {' | '.join(cells)} "
            f"| {early:.3f}{' *' if early > target else ''} | {peak} |"
        )
    return "\n".join(lines)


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
    parser.add_argument(
        "--target",
        type=float,
        default=0.02,
        help="the registration's RMSE target, marked in the docs table",
    )
    parser.add_argument(
        "--docs",
        action="store_true",
        help="write the table into docs/strain.md and results/benchmarks/bsdir_truth.json",
    )
    args = parser.parse_args()
    config = yaml.safe_load(Path("config/config.yaml").read_text())
    table = rows(config, args.early_s)
    print(printed(table))
    if args.docs:
        from doc_blocks import write_block

        write_json(
            Path(config["results_dir"]) / "benchmarks" / "bsdir_truth.json",
            {"early_s": args.early_s, "target": args.target, "rows": table},
            Meta(params={"early_s": args.early_s, "target": args.target}),
        )
        write_block(
            Path("docs/strain.md"), "strain:truth", markdown(table, args.early_s, args.target)
        )


if __name__ == "__main__":
    main()
