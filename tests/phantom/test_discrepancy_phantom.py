"""The phantom family: hidden effects written independently of the stage get the right verdict.

The generator (:mod:`cardiocal.synth.phantom_effects`) writes each effect in a form of its own on
a finer truth mesh than the stage's; the oracle (tests/phantom/hidden_phantom.py) runs the stage on
the files alone and checks the verdict contract. Each case records its row
(``record_property("case", row)``): benchmarks/discrepancy_phantom_confusion.py runs the slow cases
through pytest and tabulates them.

The default suite keeps two fast development cases: no effect (-> none) and a slipping bead (no
candidate: -> unexplained or partial). To keep them fast the stage's candidates are restricted
(config ``discrepancy_phantom.candidates``) to the two that need no FE run, so that the stage
simulates only its baseline, and the cameras run at 100 frames/s instead of 200 (the stage's
robust smoothing splines of the tracks, which cost most of a case, grow with the frame count).
The slow test runs the evaluation seeds with all four candidates at 200 frames/s.
"""

from __future__ import annotations

import copy
import json

import numpy as np
import pytest

from cardiocal.discrepancy.verdict import VerdictSettings
from cardiocal.fe import NeoHookean
from cardiocal.fe.materials import stress_and_tangent
from cardiocal.synth.markers import rig_from_truth
from cardiocal.synth.phantom_effects import (
    KINDS,
    Clock,
    ExponentialGel,
    MarkerCamera,
    TwoRegions,
    bead_play,
    draw_effect,
)

from .hidden_phantom import EVALUATION_SEEDS, detection_power, format_row, run_case, stage_settings

#: (seed, kind) of the fast cases; development seeds
FAST_CASES = ((7, "none"), (6, "marker_slip"))
FAST_CANDIDATES = ("marker_time_offset", "camera_scale")


@pytest.fixture(scope="session")
def fast_truth(tube_truth):
    """The tube truth with the cameras at 100 frames/s (module docstring)."""
    truth = copy.deepcopy(tube_truth)
    truth["cameras"]["frame_rate_hz"] = 100
    return truth


@pytest.fixture(scope="session")
def clean_runs():
    """The truth runs without an effect, shared by the cases of a pytest run (they depend on the
    drive, not on the cameras)."""
    return {}


def _run(
    seed,
    truth_meshes,
    tube_phantom,
    tube_phantom_refined,
    tube_truth,
    config,
    clean_runs,
    tmp_path,
    record_property,
    **stage,
):
    row = run_case(
        seed,
        truth_meshes,
        tube_phantom,
        tube_truth,
        tmp_path,
        stage_settings(config),
        clean_runs,
        refined_stage_mesh=tube_phantom_refined,
        **stage,
    )
    # plain types: the row crosses process boundaries (pytest-xdist workers, the benchmark's pool)
    record_property("case", json.loads(json.dumps(row, default=lambda value: value.item())))
    assert not row["failures"], format_row(row)
    return row


@pytest.mark.parametrize(("seed", "kind"), FAST_CASES)
def test_hidden_effect_fast_case(
    seed,
    kind,
    truth_meshes,
    tube_phantom,
    tube_phantom_refined,
    fast_truth,
    config,
    clean_runs,
    tmp_path,
    record_property,
):
    """The verdict is right; for the slipping bead the discovered correction is a term of its
    marker."""
    assert KINDS[seed % len(KINDS)] == kind
    row = _run(
        seed,
        truth_meshes,
        tube_phantom,
        tube_phantom_refined,
        fast_truth,
        config,
        clean_runs,
        tmp_path,
        record_property,
        candidates=FAST_CANDIDATES,
    )
    assert row["discovery_matches"] in (None, True), format_row(row)
    if (
        kind == "marker_slip"
    ):  # the discovered term of the slipping marker predicts held-out data better
        assert row["discovery_gain_percent"] > 0, format_row(row)


@pytest.mark.slow
@pytest.mark.parametrize("seed", EVALUATION_SEEDS)
def test_hidden_effect_evaluation_seed(
    seed,
    truth_meshes,
    tube_phantom,
    tube_phantom_refined,
    tube_truth,
    config,
    clean_runs,
    tmp_path,
    record_property,
):
    _run(
        seed,
        truth_meshes,
        tube_phantom,
        tube_phantom_refined,
        tube_truth,
        config,
        clean_runs,
        tmp_path,
        record_property,
    )


def test_every_kind_is_drawn_in_each_run_of_seeds():
    frames = np.linspace(0.0, 1.0, 201)
    assert {draw_effect(seed, frames, 6.0).kind for seed in EVALUATION_SEEDS[: len(KINDS)]} == set(
        KINDS
    )


def test_exponential_gel_is_neo_hookean_at_small_strain_and_stiffens_like_yeoh_b_over_2():
    """W = mu/(2b)(exp(b x) - 1) = mu/2 (x + b/2 x^2 + ...): Yeoh's C1 = mu/2, C2/C1 = b/2; its
    stress is the derivative of its energy (central differences)."""
    gel = ExponentialGel(40.0, 3.0)
    x = np.array([1e-4, 0.05])
    energy = gel.energy(3.0 + x, 0.0)
    np.testing.assert_allclose(energy[0], 20.0 * (x[0] + 1.5 * x[0] ** 2), rtol=1e-6)
    assert energy[1] > 20.0 * (x[1] + 1.5 * x[1] ** 2)  # the cubic and higher terms
    d = gel.derivatives(3.0 + x, 0.0)
    h = 1e-6
    np.testing.assert_allclose(
        d.w1, (gel.energy(3.0 + x + h, 0.0) - gel.energy(3.0 + x - h, 0.0)) / (2 * h), rtol=1e-6
    )
    np.testing.assert_allclose(d.w11, 3.0 * d.w1)


def test_two_regions_gives_each_element_its_own_law_balanced_at_rest_by_one_pressure():
    """Stress minus the first law's rest pressure (30 kPa) J F^-T: each region's neo-Hookean
    deviatoric stress mu (F - F^-T) (J = 1), zero at rest in both; the tangent is the stress's
    derivative (central differences)."""
    law = TwoRegions(NeoHookean(30.0), NeoHookean(10.0), np.array([False, True, False, True]))
    stretch = np.diag([1.2, 1 / np.sqrt(1.2), 1 / np.sqrt(1.2)])
    for F in (np.eye(3), stretch):
        P, _ = stress_and_tangent(
            law, np.broadcast_to(F, (4, 1, 3, 3)), isochoric=False, cells=slice(0, 4)
        )
        deviatoric = F - np.linalg.inv(F).T
        np.testing.assert_allclose(
            P[:, 0] - 30.0 * np.linalg.inv(F).T,
            [30 * deviatoric, 10 * deviatoric, 30 * deviatoric, 10 * deviatoric],
            atol=1e-12,
        )
    F = np.broadcast_to(stretch + 0.05 * np.arange(9).reshape(3, 3) / 9, (2, 1, 3, 3)).copy()
    _, A = stress_and_tangent(law, F, isochoric=False, cells=slice(2, 4))
    h = 1e-6
    for k, m in ((0, 1), (2, 2)):
        step = np.zeros((3, 3))
        step[k, m] = h
        plus, _ = stress_and_tangent(
            law, F + step, isochoric=False, tangent=False, cells=slice(2, 4)
        )
        minus, _ = stress_and_tangent(
            law, F - step, isochoric=False, tangent=False, cells=slice(2, 4)
        )
        np.testing.assert_allclose(A[..., k, m], (plus - minus) / (2 * h), atol=1e-6)


def test_bead_play_lags_the_tissue_by_its_play_and_holds_at_reversals():
    time_s = np.linspace(0.0, 1.0, 401)
    tissue = np.zeros((time_s.size, 3))
    tissue[:, 1] = 2.0 * np.sin(2 * np.pi * time_s)
    bead = bead_play(tissue, 0.3)
    assert np.max(np.abs(bead - tissue)) == pytest.approx(0.3)
    peak = np.argmax(tissue[:, 1])
    turned = peak + np.argmax(
        tissue[peak:, 1] < tissue[peak, 1] - 0.6
    )  # the tissue has crossed the socket
    np.testing.assert_allclose(
        bead[peak:turned, 1], tissue[peak, 1] - 0.3
    )  # held at the top of its travel
    falling = np.arange(turned, np.argmin(tissue[:, 1]))
    np.testing.assert_allclose(
        bead[falling, 1], tissue[falling, 1] + 0.3
    )  # then dragged from above
    np.testing.assert_array_equal(bead[:, [0, 2]], 0.0)


def test_marker_camera_magnifies_by_the_scale_error_at_the_marker_depth_and_roll_mixes_the_axes(
    tube_truth,
):
    top = rig_from_truth(tube_truth["cameras"])["top"]
    distance, nearer = 600.0, 600.0 * 0.05 / 1.05
    axis = (0.0, 0.0, -20.0)
    camera = MarkerCamera(top, "+x", axis, distance, 19.0 - nearer)
    a, b = np.array([19.0, 4.0, -8.0]), np.array([19.0, -4.0, -18.0])
    seen = camera.mm_to_pixels(np.stack([a, b]))
    np.testing.assert_allclose(
        seen[0] - seen[1], 1.05 * (top.mm_to_pixels(a) - top.mm_to_pixels(b))
    )
    farther = camera.mm_to_pixels(a - [1.0, 0.0, 0.0]) - camera.mm_to_pixels(axis)
    assert np.linalg.norm(farther) < np.linalg.norm(seen[0] - camera.mm_to_pixels(axis))
    rolled = MarkerCamera(top, "+x", axis, roll_rad=np.deg2rad(2.0))
    step = rolled.mm_to_pixels(a + [0.0, 0.0, 1.0]) - rolled.mm_to_pixels(
        a
    )  # 1 mm along z: image x only, unrolled
    assert abs(step[1]) == pytest.approx(
        np.sin(np.deg2rad(2.0)) * abs(step[0]) / np.cos(np.deg2rad(2.0))
    )


def test_clock_mean_delay_is_the_offset_plus_the_drift_at_mid_cycle():
    frames = np.linspace(0.0, 1.0, 201)
    clock = Clock(0.012, 0.002)
    assert clock.mean_delay_s(frames) == pytest.approx((0.012 + 0.002 * 0.5) / 1.002, rel=1e-12)
    np.testing.assert_allclose(
        (1 + clock.drift) * clock.true_time_s(frames) + clock.offset_s, frames
    )


def _even_effect(rms_noise_sds: float, series: int = 12, frames: int = 160) -> list[np.ndarray]:
    """``series`` mean-free sinusoids of one RMS (noise SDs), phases apart."""
    phase = 2 * np.pi * np.linspace(0.0, 1.0, frames)
    shapes = [np.sin(phase + k) - np.sin(phase + k).mean() for k in range(series)]
    return [rms_noise_sds * s / np.sqrt(np.mean(s**2)) for s in shapes]


def test_detection_power_is_below_the_level_at_the_tolerance_and_one_at_twice_it(config):
    """At the tolerance's RMS a level-alpha test of "within the tolerance" rejects at most alpha of
    the time; at twice it, always."""
    verdict = stage_settings(config).analysis.verdict
    at_tolerance = detection_power(
        _even_effect(verdict.structured_rms_within_noise), verdict, 500, seed=1, draws=100
    )
    assert at_tolerance <= verdict.alpha
    assert (
        detection_power(
            _even_effect(2 * verdict.structured_rms_within_noise), verdict, 500, seed=1, draws=100
        )
        == 1.0
    )


def test_detection_power_takes_the_series_as_the_unit():
    """The same RMS that twelve series share is detected; held by one series of the twelve, the
    resampled series leave it out a third of the time ((11/12)^12), and it is not."""
    verdict = VerdictSettings()
    spread = _even_effect(0.8)
    one = [np.zeros_like(s) for s in spread]
    one[0] = np.sqrt(12) * spread[0]
    assert detection_power(spread, verdict, 500, seed=2, draws=100) > 0.95
    assert detection_power(one, verdict, 500, seed=2, draws=100) < 0.05
