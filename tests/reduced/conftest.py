"""Fixtures of the reduced-model tests: a baseline muscle law, the paper's specimen, twitch files,
the independent code's 0D beat."""

from __future__ import annotations

import copy
import csv
from pathlib import Path

import numpy as np
import pytest

from cardiocal.muscle import (
    CrossBridge,
    ExponentialPassive,
    MuscleLaw,
    PiecewiseLinear,
    Relaxation,
    SeriesElement,
    TwitchActivation,
)
from cardiocal.muscle.config import law_from_config
from cardiocal.reduced import Fiber
from cardiocal.synth.cavity_truth import event_cavity_from_config, simulate_event_loop


def baseline_law() -> MuscleLaw:
    """The phantom's truth law without its preload-dependent relaxation (the model itself)."""
    return MuscleLaw(
        passive=ExponentialPassive(9.0e4, 4.0e-3, 9.0e4, 4.0e-3, 100.0),
        series=SeriesElement(5.0e6, 100.0),
        crossbridge=CrossBridge(
            6.0e4, 2.5e4, PiecewiseLinear((0.0, 0.2, 0.4), np.array([0.0, 0.55, 1.0]))
        ),
        relaxation=Relaxation(0.12, PiecewiseLinear((0.15, 0.4), np.array([1.8, 1.0]))),
        activation=TwitchActivation(25.0, 18.0, 0.012, 0.13),
    )


@pytest.fixture()
def law() -> MuscleLaw:
    return baseline_law()


@pytest.fixture()
def fiber() -> Fiber:
    return Fiber(5.0e-3, 1.3e-3, 1, 1000.0)


def write_twitches(
    folder: Path,
    rows: list[tuple[float, float | None, np.ndarray, np.ndarray, np.ndarray]],
    radius_mm: float = 1.3,
) -> tuple[Path, Path]:
    """Write twitches.csv (preload_mn, afterload_mn or None, time_s, length_mm, force_mn) and
    specimen.yaml."""
    folder.mkdir(parents=True, exist_ok=True)
    csv_path, yaml_path = folder / "twitches.csv", folder / "specimen.yaml"
    with open(csv_path, "w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(["preload_mn", "afterload_mn", "time_s", "length_mm", "force_mn"])
        for preload, afterload, time_s, length_mm, force_mn in rows:
            for t, length, force in zip(time_s, length_mm, force_mn, strict=True):
                writer.writerow(
                    [
                        preload,
                        "" if afterload is None else afterload,
                        f"{t:.6f}",
                        f"{length:.6f}",
                        f"{force:.4f}",
                    ]
                )
    yaml_path.write_text(f"length_mm: 5.0\nradius_mm: {radius_mm}\ntemperature_c: 25.0\n")
    return csv_path, yaml_path


@pytest.fixture(scope="session")
def paper_beat(config):
    """The config's 0D section and fibre law, and the beat of the paper set by the independent
    event-driven code (:mod:`cardiocal.synth.cavity_truth`, about 20 s)."""
    section = copy.deepcopy(config["cavity0d"])
    law = law_from_config(config["fiber"]["law"], "config", "fiber.law")
    model = event_cavity_from_config(section, law)
    beat = simulate_event_loop(
        model, float(section["initial_arterial_pressure_pa"]), 1e-3, rtol=1e-6
    )
    return section, law, beat
