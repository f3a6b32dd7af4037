"""Would the registration-error draws correct the tagged-MRI strains' bias? For each case, sector
and component of the strain-witness preset's run (``results/strain_witness/strain/case_<X>.h5``,
which holds the draws: ``strain.registration_error.estimate``), the RMSE over the frames against
the truth run's in-plane slice strain (what an image of the slice shows;
``bsdir_speed.truth_of``) of

    BSDIR              the workflow's registration of the series,
    BSDIR - mean(d_k)  the series less the draws' mean (a parametric-bootstrap bias correction),

with the RMS of the draws' mean against that of one draw (near 1: the draws agree with each other)
and the cosine of the draws' mean with the series' own error (near 1: they share it).

    .venv/bin/python benchmarks/registration_bias_correction.py   # after the preset's run

Writes ``results/benchmarks/registration_bias_correction.json``; docs/discrepancy.md, "The
tagged-MRI strains as a second witness", quotes it.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
from bsdir_speed import truth_of
from bsdir_truth import COMPONENTS
from presets import preset_config

from cardiocal.imaging.strain import sector_mean
from cardiocal.imaging.strain_store import SectorStrains
from cardiocal.imaging.tagged_io import read_sectors, read_tagged_series
from cardiocal.io import atomic_path

ROOT = Path(__file__).resolve().parents[1]
PRESET = ROOT / "config" / "presets" / "strain_witness.yaml"
RECORD = ROOT / "results" / "benchmarks" / "registration_bias_correction.json"


def rms(values: np.ndarray) -> float:
    """Root mean square over the frames."""
    return float(np.sqrt(np.mean(np.square(values))))


def rows(config: dict) -> list[dict]:
    """One row a case, sector and component (module docstring)."""
    results, raw = ROOT / config["results_dir"], ROOT / config["data_dir"]
    out = []
    for case in sorted(config["cases"]):
        tagged = config["cases"][case].get("tagged")
        if not tagged:
            continue
        series = read_tagged_series(raw / tagged)
        sectors = read_sectors(raw / config["strain"]["sectors"], series.grid)
        _, in_plane, defined = truth_of(series, sectors, case)
        strains = SectorStrains.read(results / "strain" / f"case_{case}.h5")
        if not strains.registration_error:
            raise SystemExit(f"{results / 'strain' / f'case_{case}.h5'}: no registration_error")
        for name in sectors:
            for c in COMPONENTS:
                error = strains.bsdir[name][c] - sector_mean(in_plane[c], defined[name])
                draws = np.array([draw[name][c] for draw in strains.registration_error])
                mean = draws.mean(axis=0)
                out.append(
                    {
                        "case": case,
                        "sector": name,
                        "component": c,
                        "rmse_bsdir": rms(error),
                        "rmse_corrected": rms(error - mean),
                        "draws_mean_over_one_draw": rms(mean) / np.mean([rms(d) for d in draws]),
                        "cosine_with_own_error": float(
                            error @ mean / (np.linalg.norm(error) * np.linalg.norm(mean))
                        ),
                    }
                )
    return out


def main() -> None:
    table = rows(preset_config(PRESET))
    print(f"{'case':5}{'sector':7}{'comp':5}{'BSDIR':>8}{'corrected':>10}{'mean/one':>9}{'cos':>6}")
    for r in table:
        print(
            f"{r['case']:5}{r['sector']:7}{r['component']:5}{r['rmse_bsdir']:8.4f}"
            f"{r['rmse_corrected']:10.4f}{r['draws_mean_over_one_draw']:9.2f}"
            f"{r['cosine_with_own_error']:+6.2f}"
        )
    with atomic_path(RECORD) as tmp:
        tmp.write_text(json.dumps(table, indent=1) + "\n")


if __name__ == "__main__":
    main()
