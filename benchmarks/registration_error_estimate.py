"""Is the registration's error estimated on the model's motion the size and kind of the actual one?

For each case of the shipped phantom: the actual error of the registration, BSDIR's sector strains
of the shipped series (``results/strain/case_<X>.h5``) minus the truth's in-plane Green strain on
the same pixels (as ``bsdir_truth.py``), and the stage's estimate,
:func:`cardiocal.imaging.registration_error.registration_error` on the workflow's FE run of the case
(fixed base, the segmented mesh: not the truth's motion), K noise draws (config
``strain.registration_error.draws``). Per case, sector and component, over the frames up to the
strain witness's ``last_frame_s`` (the reference, zero in both, included as the stage has it): the
RMS of the actual error and of the draws, the draws' cosines with the actual error (range), and the
actual error's reduced chi-square against the series' noise SD (second differences of the BSDIR
series, as the stage takes it) alone, with the draws' second moment (sigma^2 I + (1/K) sum
e_k e_k^T) and with the stage's Gaussian process
(:func:`cardiocal.imaging.registration_error.covariance_roots`), each through
:class:`cardiocal.discrepancy.residuals.LowRankModelError`: about 1 if the covariance holds the
error, below 1 if it overstates it. Needs the workflow's results (``make run``):

    env -u OPENBLAS_CORETYPE -u OPENBLAS_L2_SIZE \\
        .venv/bin/python benchmarks/registration_error_estimate.py [--draws K] [--docs]
    .venv/bin/python benchmarks/registration_error_estimate.py --from-json --docs  # the record's

Writes ``results/benchmarks/registration_error_estimate.json``; ``--docs`` the table into
docs/strain.md (block ``strain:registration_error``).
"""

from __future__ import annotations

import argparse
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
import yaml

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "results" / "benchmarks" / "registration_error_estimate.json"
COMPONENTS = ("Err", "Ezz", "Erz")


def truth_sector_strain(case: str, series, sectors) -> dict[str, dict[str, np.ndarray]]:
    """The truth's in-plane Green strain, sector means over the pixels where it is defined
    (``bsdir_speed.truth_of``)."""
    from cardiocal.imaging.strain import sector_mean

    sys.path.insert(0, str(ROOT / "benchmarks"))
    from bsdir_speed import truth_of

    _, exact, defined = truth_of(series, sectors, case)
    return {
        name: {c: sector_mean(exact[c], mask) for c in COMPONENTS} for name, mask in defined.items()
    }


def chi2_rows(actual: np.ndarray, draws: np.ndarray, noise_sd: float) -> dict:
    """The actual error (n,) against the draws (K, n): sizes, cosines and reduced chi-squares
    against the noise alone, with the draws' second moment, and with the stage's Gaussian process
    (:func:`cardiocal.imaging.registration_error.covariance_roots`)."""
    from cardiocal.discrepancy.residuals import LowRankModelError
    from cardiocal.imaging.registration_error import covariance_roots

    def chi2(shapes: np.ndarray) -> float:
        whitened = LowRankModelError.of(shapes, noise_sd).projected(actual)
        return float(np.mean((whitened / noise_sd) ** 2))

    norms = np.linalg.norm(draws, axis=1) * np.linalg.norm(actual)
    cosines = np.divide(draws @ actual, norms, out=np.zeros(len(draws)), where=norms > 0)
    return {
        "actual_rms": float(np.sqrt(np.mean(actual**2))),
        "draw_rms": float(np.sqrt(np.mean(draws**2))),
        "cosine_range": [float(cosines.min()), float(cosines.max())],
        "noise_sd": noise_sd,
        "chi2_noise": float(np.mean((actual / noise_sd) ** 2)),
        "chi2_with_draws": chi2(draws / np.sqrt(len(draws))),
        "chi2_with_process": chi2(covariance_roots(draws).T),
    }


def case_rows(case: str, config: dict, draws: int | None, last_frame_s: float) -> list[dict]:
    from cardiocal.discrepancy.residuals import second_difference_noise_sd
    from cardiocal.imaging.registration import BsdirSettings
    from cardiocal.imaging.registration_error import RegistrationErrorSettings, registration_error
    from cardiocal.imaging.strain_store import SectorStrains
    from cardiocal.imaging.tagged_io import read_sectors, read_tagged_series
    from cardiocal.mesh import load_phantom_mesh
    from cardiocal.phantom.fe_store import PhantomCase

    results, raw = ROOT / config["results_dir"], ROOT / config["data_dir"]
    mesh, _ = load_phantom_mesh(results / "mesh" / "phantom.h5")
    series = read_tagged_series(raw / config["cases"][case]["tagged"])
    sectors = read_sectors(raw / config["strain"]["sectors"], series.grid)
    fe_h5 = results / "fe" / f"case_{case}.h5"
    solution = PhantomCase.read(fe_h5, states=True).states.solution(
        mesh, config["phantom_fe"]["shear_modulus_kpa"], fe_h5
    )
    bsdir = BsdirSettings.from_config(config["strain"]["bsdir"])
    settings = RegistrationErrorSettings.from_config(config["strain"]["registration_error"])
    if draws is not None:
        settings = replace(settings, draws=draws)
    start = time.perf_counter()
    estimate = registration_error(solution, series, sectors, bsdir, settings)
    seconds = time.perf_counter() - start
    measured = SectorStrains.read(results / "strain" / f"case_{case}.h5").bsdir
    truth = truth_sector_strain(case, series, sectors)
    frames = series.frame_time_s <= last_frame_s + 1e-9
    rows = []
    for name in sectors:
        for c in COMPONENTS:
            actual = (measured[name][c] - truth[name][c])[frames]
            sample = np.array([draw[name][c][frames] for draw in estimate])
            noise = second_difference_noise_sd(measured[name][c][frames])
            rows.append(
                {
                    "case": case,
                    "sector": name,
                    "component": c,
                    **chi2_rows(actual, sample, noise),
                    "actual": actual.tolist(),
                    "draws": sample.tolist(),
                }
            )
    rows[-1]["seconds"] = seconds
    return rows


def markdown(rows: list[dict], draws: int, shifts_text: str, last_frame_s: float) -> str:
    lines = [
        "| case | sector | component | actual RMS | draws' RMS | draws' cosines | noise SD | "
        "chi2 / n: noise alone | + draws' second moment | + Gaussian process |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        low, high = r["cosine_range"]
        lines.append(
            f"| {r['case']} | {r['sector']} | {r['component']} | {r['actual_rms']:.4f} | "
            f"{r['draw_rms']:.4f} | {low:+.2f} to {high:+.2f} | {r['noise_sd']:.4f} | "
            f"{r['chi2_noise']:.1f} | {r['chi2_with_draws']:.1f} | "
            f"{r['chi2_with_process']:.1f} |"
        )
    pooled = {
        key: float(np.mean([r[key] for r in rows]))
        for key in ("chi2_noise", "chi2_with_draws", "chi2_with_process")
    }
    lines += [
        "",
        f"{draws} draws a case; frames up to {last_frame_s:g} s; "
        f"control-grid placements {shifts_text}. Mean over the 12 series: chi2 / n "
        f"{pooled['chi2_noise']:.1f} against the noise alone, {pooled['chi2_with_draws']:.1f} "
        f"with the draws' second moment, {pooled['chi2_with_process']:.1f} with the Gaussian "
        "process.",
    ]
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--draws", type=int, default=None, help="default: the config's")
    parser.add_argument("--jobs", type=int, default=2, help="cases at once")
    parser.add_argument("--docs", action="store_true")
    parser.add_argument(
        "--from-json",
        action="store_true",
        help="the table from the record's draws, no registration",
    )
    args = parser.parse_args()
    config = yaml.safe_load((ROOT / "config" / "config.yaml").read_text())
    last = float(config["discrepancy_phantom"]["strain_witness"]["last_frame_s"])
    draws = args.draws or int(config["strain"]["registration_error"]["draws"])
    from concurrent.futures import ProcessPoolExecutor
    from functools import partial

    if args.from_json:
        import json

        record = json.loads(OUT.read_text())
        draws, last = record["draws"], record["last_frame_s"]
        rows = [
            {**r, **chi2_rows(np.array(r["actual"]), np.array(r["draws"]), r["noise_sd"])}
            for r in record["rows"]
        ]
    else:
        with ProcessPoolExecutor(args.jobs) as pool:
            per_case = list(
                pool.map(
                    partial(case_rows, config=config, draws=draws, last_frame_s=last), ("A", "B")
                )
            )
        rows = [r for case in per_case for r in case]
    shifts = config["strain"]["bsdir"]["grid_shifts"]
    table = markdown(rows, draws, ", ".join(f"{s:g}" for s in shifts), last)
    print(table)
    from cardiocal.io import Meta, write_json

    write_json(
        OUT,
        {"rows": rows, "draws": draws, "grid_shifts": list(shifts), "last_frame_s": last},
        Meta(params={"draws": draws}),
    )
    if args.docs:
        sys.path.insert(0, str(ROOT / "benchmarks"))
        from doc_blocks import write_block

        write_block(ROOT / "docs" / "strain.md", "strain:registration_error", table)


if __name__ == "__main__":
    main()
