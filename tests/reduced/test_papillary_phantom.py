"""The papillary phantom carries the paper's effect: at the low preload relaxation comes later."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from cardiocal.reduced import Fiber, Protocol, simulate_twitches
from cardiocal.synth.papillary import TwitchActivation, truth_law


def half_relaxation_time(sim, row):
    force = sim.force_n[row]
    peak = int(np.argmax(force))
    level = 0.5 * (force[peak] + force[-1])
    return sim.time_s[peak + np.flatnonzero(force[peak:] < level)[0]]


def test_truth_relaxes_later_at_the_low_preload_only(truth):
    law = truth_law(truth)
    activation = law.activation
    baseline = dataclasses.replace(
        law,
        activation=TwitchActivation(
            activation.k_atp_per_s,
            activation.k_rs_per_s,
            activation.onset_s,
            activation.duration_s,
            activation.ramp_s,
        ),
    )
    section = truth["papillary"]
    fiber = Fiber(
        section["specimen"]["length_mm"] * 1e-3, section["specimen"]["radius_mm"] * 1e-3, 1, 1000.0
    )
    preloads = np.array([section["preloads_mn"]["high"], section["preloads_mn"]["low"]]) * 1e-3
    protocol = Protocol(preloads, np.full(2, np.inf), 0.5, 5e-4)
    with_effect, without = (
        simulate_twitches(law, fiber, protocol),
        simulate_twitches(baseline, fiber, protocol),
    )
    shift = [
        half_relaxation_time(with_effect, k) - half_relaxation_time(without, k) for k in range(2)
    ]
    extra = section["preload_dependent_relaxation"]
    expected_low = extra["delay_s_per_strain"] * (
        extra["reference_strain"] - with_effect.preload_strain[1]
    )
    assert abs(shift[0]) < 2e-3
    assert shift[1] > 0.5 * expected_low > 0.01


def test_synth_rewrites_the_shipped_files(truth, repo_root, tmp_path):
    """The committed data/raw/papillary files are exactly what `cardiocal synth` writes from the
    truth."""
    from cardiocal.synth.papillary import synthesize

    written = synthesize(truth, tmp_path, int(truth["seed"]))
    for path in written:
        assert (
            path.read_bytes() == (repo_root / "data" / "raw" / "papillary" / path.name).read_bytes()
        ), path.name


@pytest.mark.slow
def test_calibrated_baseline_relaxes_too_early_at_the_low_preload(repo_root, config):
    """Fig 3(d): with one set of relaxation parameters the model fits the high preload and relaxes
    earlier than the low-preload data."""
    from cardiocal.calibrate.fiber import (
        CalibrationSettings,
        calibrate,
        relaxation_masks,
        twitch_traces,
    )
    from cardiocal.calibrate.papillary_data import read_papillary
    from cardiocal.muscle import law_from_config

    raw = repo_root / config["data_dir"]
    data = read_papillary(
        raw / config["papillary"]["twitches"], raw / config["papillary"]["specimen"]
    )
    result = calibrate(
        data,
        law_from_config(config["fiber"]["law"]),
        CalibrationSettings.from_config(config["fiber"]),
    )
    traces = twitch_traces(result)
    masks = relaxation_masks(data)
    low, high = min(data.preloads_n), max(data.preloads_n)
    signed = {p: [] for p in (low, high)}
    for twitch, trace, mask in zip(data.twitches, traces, masks, strict=True):
        signed[twitch.preload_n].append(
            np.mean((trace["force_model_n"] - trace["force_measured_n"])[mask])
        )
    assert result.joint.residual_sd > 3.0  # the baseline cannot reach the noise level
    assert np.mean(signed[low]) < 0 and abs(np.mean(signed[low])) > 2 * abs(np.mean(signed[high]))
