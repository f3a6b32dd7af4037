"""Calibration of the 1D fibre: stages against exact values, and the inverse crime (truth = the
model)."""

from __future__ import annotations

import json

import h5py
import numpy as np

from cardiocal.calibrate.fiber import (
    CalibrationSettings,
    calibrate,
    calibrate_passive,
    static_balance_points,
)
from cardiocal.calibrate.fiber_store import FiberCalibrationRecord, read_calibrated_law
from cardiocal.calibrate.papillary_data import read_papillary
from cardiocal.io import Meta
from cardiocal.muscle import get_parameter, law_from_config, law_to_config, with_parameters
from cardiocal.reduced import Fiber, Protocol, simulate_twitches

from .conftest import baseline_law, write_twitches


def synthetic_twitches(
    tmp_path,
    law,
    preloads_mn,
    fractions,
    duration_s=0.4,
    force_sd_mn=0.3,
    length_sd_mm=0.002,
    seed=7,
):
    """Twitches of ``law`` itself, sampled at 1 kHz (simulated with a 0.125 ms step) with noise."""
    return write_twitches(
        tmp_path,
        synthetic_rows(law, preloads_mn, fractions, duration_s, force_sd_mn, length_sd_mm, seed),
    )


def synthetic_rows(
    law, preloads_mn, fractions, duration_s=0.4, force_sd_mn=0.3, length_sd_mm=0.002, seed=7
):
    """The rows of :func:`synthetic_twitches` (for
    :func:`~tests.reduced.conftest.write_twitches`)."""
    fiber = Fiber(5e-3, 1.3e-3, 1, 1000.0)
    preloads = np.array(preloads_mn) * 1e-3
    peaks = simulate_twitches(
        law, fiber, Protocol(preloads, np.full(preloads.size, np.inf), duration_s, 1.25e-4)
    ).force_n.max(axis=1)
    pre, after = [], []
    for p, top in zip(preloads, peaks, strict=True):
        pre += [p] * (1 + len(fractions))
        after += [np.inf] + [round((p + f * (top - p)) * 1e4) / 1e4 for f in fractions]
    sim = simulate_twitches(
        law, fiber, Protocol(np.array(pre), np.array(after), duration_s, 1.25e-4)
    )
    rng = np.random.default_rng(seed)
    t = sim.time_s[::8]
    rows = []
    for b in range(len(pre)):
        length = sim.length_m[b, ::8] * 1e3 + rng.normal(0, length_sd_mm, t.size)
        force = sim.force_n[b, ::8] * 1e3 + rng.normal(0, force_sd_mn, t.size)
        rows.append(
            (
                round(pre[b] * 1e3, 4),
                None if not np.isfinite(after[b]) else round(after[b] * 1e3, 4),
                t,
                length,
                force,
            )
        )
    return rows


def test_passive_stage_recovers_C0_C2_from_two_equilibria(tmp_path, config):
    truth = baseline_law()
    csv_path, yaml_path = synthetic_twitches(
        tmp_path, truth, [3.0, 10.0], [], duration_s=0.05, force_sd_mn=1e-4, length_sd_mm=1e-7
    )
    data = read_papillary(csv_path, yaml_path)
    start = with_parameters(truth, {"passive.C0_pa": 3.0e4, "passive.C2_pa": 2.0e5})
    fitted, _ = calibrate_passive(start, data)
    assert np.isclose(fitted.passive.C0_pa, 9.0e4, rtol=1e-3)
    assert np.isclose(fitted.passive.C2_pa, 9.0e4, rtol=1e-3)


def test_static_balance_points_lie_on_sigma0_n0(tmp_path):
    """At maximum shortening tau_c = n0(ec) sigma0 u+/(u+ + w u-) ~ n0(ec) sigma0: the points of
    stage 2 fall on the truth curve to within the incompleteness of the activation."""
    truth = baseline_law()
    csv_path, yaml_path = synthetic_twitches(
        tmp_path, truth, [10.0], [0.3, 0.6], force_sd_mn=1e-3, length_sd_mm=1e-6
    )
    ec, tau = static_balance_points(truth, read_papillary(csv_path, yaml_path))
    n0, _ = truth.crossbridge.n0(ec[None, :])
    assert ec.size == 3
    assert np.all(np.abs(tau / (2.5e4 * n0[0]) - 1.0) < 0.1)


def test_inverse_crime_is_fitted_to_the_noise_and_recovers_the_truth(tmp_path, config):
    """Data from the baseline model itself: the full sequence + joint fit reaches the noise level
    and every identifiable joint parameter is within 3 standard errors of its true value."""
    truth = baseline_law()
    csv_path, yaml_path = synthetic_twitches(tmp_path, truth, [3.0, 10.0], [0.2, 0.5, 0.8])
    data = read_papillary(csv_path, yaml_path)
    settings = CalibrationSettings.from_config(config["fiber"])
    result = calibrate(data, law_from_config(config["fiber"]["law"]), settings)
    joint = result.joint
    assert 0.9 < joint.residual_sd < 1.15, joint.residual_sd
    for name, value, se, ok, at_bound in zip(
        joint.names,
        joint.value,
        joint.standard_error,
        joint.identifiable,
        joint.at_bound,
        strict=True,
    ):
        true = float(get_parameter(truth, name))
        if at_bound:  # n0 = 0 at ec = 0 in the truth: the fit lands on the bound, flagged
            assert not ok and abs(value - true) < 1e-3, (name, value, true)
        else:
            assert ok, (name, joint.reasons[joint.names.index(name)])
            assert abs(value - true) < 3.0 * se, (name, value, true, se)
    assert list(joint.names[k] for k in np.flatnonzero(joint.at_bound)) == ["crossbridge.n0[0]"]
    # the exponents of the passive law are not separately identifiable from C0, C2 (flagged)
    probe = dict(zip(result.probe.names, result.probe.identifiable, strict=True))
    assert not probe["passive.C1"] and not probe["passive.C0_pa"]
    # the fixed parameters are at the truth's values: each is tested and none is freed
    assert result.freed == () and [t.name for t in result.held_fixed] == list(settings.probe)
    for test in result.held_fixed:
        assert not test.freed and test.value == test.initial_value == float(
            get_parameter(truth, test.name)
        ), test
        assert test.p_value > test.p_threshold or test.relative_se > settings.max_relative_se, test
    # outputs: parameters with units and uncertainty, traces of every twitch, RMSE per twitch
    FiberCalibrationRecord.of(result, data).write(
        tmp_path / "calibration.h5",
        tmp_path / "calibration.json",
        Meta(params={}, inputs=(csv_path,)),
    )
    record = FiberCalibrationRecord.read(tmp_path / "calibration.h5", tmp_path / "calibration.json")
    payload = record.summary
    stored = json.loads((tmp_path / "calibration.json").read_text())
    assert stored["parameters"]["crossbridge.sigma0_pa"]["units"] == "Pa" and len(
        stored["twitches"]
    ) == len(data.twitches)
    held = {t["name"]: t for t in stored["held_fixed"]}
    assert (
        list(held) == list(settings.probe)
        and held["series.Es_pa"]["units"] == "Pa"
        and held["passive.eta_pa_s"]["units"] == "Pa s"
    )
    assert all(
        t["freed"] is False
        and t["value"] == t["initial_value"]
        and t["decision"]
        and 0 <= t["p_value"] <= 1
        for t in held.values()
    )
    assert all(
        t["force_rmse_mn"] < 0.5 and t["length_rmse_mm"] < 0.004 for t in payload["twitches"]
    )
    with h5py.File(tmp_path / "calibration.h5", "r") as handle:
        assert handle["parameters/activation.k_atp_per_s"].attrs["units"] == "1/s"
        assert handle["parameters/activation.k_atp_per_s"].attrs["standard_error"] > 0
        assert len(handle["twitches"]) == len(data.twitches)
        first = handle["twitches/00"]
        assert (
            first["force_measured_mn"].attrs["units"] == "mN"
            and first["force_model_mn"].shape == first["time_s"].shape
        )
    # the store reads back the calibrated law itself, and every twitch as written
    assert law_to_config(read_calibrated_law(tmp_path / "calibration.json")) == law_to_config(
        result.law
    )
    assert len(record.twitches) == len(data.twitches)
    np.testing.assert_allclose(
        record.twitches[0].traces["force_measured_mn"], data.twitches[0].force_n * 1e3
    )
