"""Hidden effects of the fibre family written independently of the stage.

The generator (:mod:`cardiocal.synth.papillary_effects`) shares nothing with the stage's
candidates: these tests check that (its imports), that its truth is another muscle (its held-fixed
parameters differ from the config's), the physics of its own effect classes, and then run cases
through the oracle (tests/discrepancy/hidden_fiber.py) as a user would: the files read back,
calibrated from the config, analysed, the verdict checked against the contract's right answer.
"""

from __future__ import annotations

import ast
import importlib.util
import json
from pathlib import Path

import numpy as np
import pytest

from cardiocal.muscle.config import law_from_config
from cardiocal.muscle.laws import UNIAXIAL, SeriesElement, TwitchActivation, TwitchContext
from cardiocal.synth import papillary_effects as effects
from cardiocal.synth.papillary_effects import (
    CANDIDATE_KINDS,
    DEVELOPMENT_SEEDS,
    EVALUATION_SEEDS,
    FULL_SIGNAL,
    KINDS,
    OUT_OF_LIST_KINDS,
    SHORT_SIGNAL,
    ExponentialSeries,
    HillLengthActivation,
    PreloadSlowedRelaxation,
    QuadraticDragLaw,
    SecondOrderTransducer,
    draw_case,
    draw_effect,
)

spec = importlib.util.spec_from_file_location(
    "hidden_fiber", Path(__file__).with_name("hidden_fiber.py")
)
hidden_fiber = importlib.util.module_from_spec(spec)
spec.loader.exec_module(hidden_fiber)

#: the parameters the calibration holds fixed (config fiber.calibration.probe)
FIXED = ("passive.C1", "passive.C3", "passive.eta_pa_s", "series.Es_pa", "series.mu_pa_s")


@pytest.fixture(scope="module")
def section(truth):
    return truth["papillary"]


def test_generator_shares_nothing_with_the_stage():
    """The generator imports nothing of the stage's candidates, the stage or the calibration."""
    tree = ast.parse(Path(effects.__file__).read_text())
    imported = {node.module for node in ast.walk(tree) if isinstance(node, ast.ImportFrom)} | {
        a.name for node in ast.walk(tree) if isinstance(node, ast.Import) for a in node.names
    }
    forbidden = [
        name
        for name in imported
        if name
        and name.startswith(
            ("cardiocal.muscle.extensions", "cardiocal.discrepancy", "cardiocal.calibrate")
        )
    ]
    assert not forbidden, forbidden
    assert (
        effects.TRUTH_DISCRETISATION.elements >= 2
        and effects.TRUTH_DISCRETISATION.time_step_s <= 2.5e-4
    )


def test_seeds_cycle_through_every_kind_and_evaluation_is_disjoint():
    assert [draw_effect(seed).kind for seed in range(len(KINDS))] == list(KINDS)
    assert (
        set(KINDS) == {"none", *CANDIDATE_KINDS, *OUT_OF_LIST_KINDS} and len(OUT_OF_LIST_KINDS) >= 2
    )
    assert not set(DEVELOPMENT_SEEDS) & set(EVALUATION_SEEDS)
    counts = {
        kind: sum(draw_effect(seed).kind == kind for seed in EVALUATION_SEEDS) for kind in KINDS
    }
    assert set(counts.values()) == {8}, counts


def test_truth_is_another_muscle(config, section):
    """Per seed the muscle differs from the config's initial law, the parameters the calibration
    holds fixed included (each differs by more than 5 % in at least 7 of 8 seeds), and the draws
    are within their ranges."""
    initial = config["fiber"]["law"]
    moved = {name: 0 for name in FIXED}
    for seed in range(8):
        law = draw_case(seed, section, kind="none").law
        for name in FIXED:
            part, key = name.split(".")
            moved[name] += abs(law[part][key] / initial[part][key] - 1.0) > 0.05
        low, high = effects.MUSCLE_RANGES["series.Es_pa"]
        assert low <= law["series"]["Es_pa"] <= high
    assert min(moved.values()) >= 7, moved


def test_recording_order_is_drawn_and_the_isometric_twitch_leads(section):
    orders = {draw_case(seed, section).order for seed in range(4)}
    assert len(orders) > 1
    for order in orders:
        for p in range(len(section["preloads_mn"])):
            block = [f for q, f in order if q == p]
            assert block[0] is None and sorted(block[1:]) == list(
                range(len(FULL_SIGNAL.afterload_fractions))
            )


def test_exponential_series_derives_from_its_energy_and_is_linear_for_small_exponent():
    element = ExponentialSeries(5.0e6, 100.0, 120.0)
    e, ec, h = np.array([[0.31]]), np.array([[0.30]]), 1e-7
    S, S_e, S_ec = element.stress(e, ec)
    assert S == pytest.approx(
        -(element.energy(e, ec + h) - element.energy(e, ec - h)) / (2 * h), rel=1e-6
    )
    assert S_e == pytest.approx(
        (element.stress(e + h, ec)[0] - element.stress(e - h, ec)[0]) / (2 * h), rel=1e-6
    )
    assert S_ec == pytest.approx(
        (element.stress(e, ec + h)[0] - element.stress(e, ec - h)[0]) / (2 * h), rel=1e-6
    )
    es = (0.31 - 0.30) / 1.6
    assert S / SeriesElement(5.0e6, 100.0).stress(e, ec)[0] == pytest.approx(
        np.expm1(120.0 * es) / (120.0 * es), rel=1e-12
    )
    for ours, paper in zip(
        ExponentialSeries(5.0e6, 100.0, 1e-6).stress(e, ec),
        SeriesElement(5.0e6, 100.0).stress(e, ec),
        strict=True,
    ):
        assert ours == pytest.approx(paper, rel=1e-6)


def test_hill_length_activation_derivative_and_normalisation():
    base = TwitchActivation(25.0, 18.0, 0.012, 0.13)
    activation = HillLengthActivation(base, 10.0, 1.25)
    context = TwitchContext(np.array([0.01]), np.array([np.inf]), np.array([0.3]))
    t, h = np.array([0.05]), 1e-7
    top = np.array([[activation.top_strain]])
    assert activation.rates(t, context, top)[0] == pytest.approx(
        base.rates(t, context, top)[0], rel=1e-12
    )
    ec = np.array([[0.33]])
    u_plus, _, du_plus, _ = activation.rates(t, context, ec)
    numeric = (
        activation.rates(t, context, ec + h)[0] - activation.rates(t, context, ec - h)[0]
    ) / (2 * h)
    assert du_plus == pytest.approx(numeric, rel=1e-6) and u_plus < base.rates(t, context, ec)[0]


def test_preload_slowed_relaxation_saturates_in_the_preload():
    """The extra duration is delay_s at zero preload, half of it at F_half, nearly none well
    above."""
    base = TwitchActivation(25.0, 18.0, 0.012, 0.13)
    activation = PreloadSlowedRelaxation(base, 0.03, 0.3, 5e-3)
    fraction = activation.low_preload_fraction(np.array([0.0, 5e-3, 20e-3]))
    assert fraction == pytest.approx([1.0, 0.5, 1.0 / 257.0])
    context = TwitchContext(np.array([3e-3, 10e-3]), np.full(2, np.inf), np.array([0.2, 0.4]))
    t = np.full(2, 0.012 + 0.13 + 0.01)  # just after the paper's activation ends
    u_plus, u_minus, _, _ = activation.rates(t, context, np.zeros((2, 1)))
    assert (
        u_plus[0, 0] > 0 and u_minus[1, 0] > 0
    )  # the low preload still binds, the high one releases


def test_quadratic_drag_derivatives():
    law = law_from_config(
        {
            "passive": {"C0_pa": 9e4, "C1": 4e-3, "C2_pa": 9e4, "C3": 4e-3, "eta_pa_s": 100.0},
            "series": {"Es_pa": 5e6, "mu_pa_s": 100.0},
            "crossbridge": {
                "k0_pa": 6e4,
                "sigma0_pa": 2.5e4,
                "n0": {"strain": [0.0, 0.4], "value": [0.0, 1.0]},
            },
            "relaxation": {"alpha_r_s": 0.12, "m0": {"strain": [0.15, 0.4], "value": [1.5, 1.0]}},
            "activation": {
                "k_atp_per_s": 25.0,
                "k_rs_per_s": 18.0,
                "onset_s": 0.012,
                "duration_s": 0.13,
                "ramp_s": 0.002,
            },
        }
    )
    drag = QuadraticDragLaw(
        law.passive, law.series, law.crossbridge, law.relaxation, law.activation, drag_pa_s2=150.0
    )
    C, C_dot, h = np.array([[1.6]]), np.array([[-3.0]]), 1e-6
    stress, d_C, d_C_dot = drag.viscous_stress(UNIAXIAL, C, C_dot)
    q, _ = UNIAXIAL.viscous_factor(C)
    assert stress - law.viscous_stress(UNIAXIAL, C, C_dot)[0] == pytest.approx(
        0.5 * 150.0 * q * C_dot * 3.0, rel=1e-12
    )
    assert d_C == pytest.approx(
        (
            drag.viscous_stress(UNIAXIAL, C + h, C_dot)[0]
            - drag.viscous_stress(UNIAXIAL, C - h, C_dot)[0]
        )
        / (2 * h),
        rel=1e-6,
    )
    assert d_C_dot == pytest.approx(
        (
            drag.viscous_stress(UNIAXIAL, C, C_dot + h)[0]
            - drag.viscous_stress(UNIAXIAL, C, C_dot - h)[0]
        )
        / (2 * h),
        rel=1e-6,
    )


def test_second_order_transducer_lags_a_ramp_by_two_zeta_over_omega():
    """Unit gain at rest, and a ramp's steady lag is 2 zeta / w_n (the exact second-order
    result)."""
    sensor = SecondOrderTransducer(40.0, 0.7)
    time_s = np.arange(0.0, 0.5, 1.25e-4)
    ramp = np.clip(time_s - 0.05, 0.0, None)
    recorded = sensor.record(time_s, np.stack([ramp, np.full_like(ramp, 3.0)]))
    assert np.allclose(recorded[1], 3.0, rtol=1e-12)
    lag = ramp[-1] - recorded[0, -1]
    assert lag == pytest.approx(sensor.low_frequency_delay_s, rel=1e-3)
    assert sensor.low_frequency_delay_s == pytest.approx(2 * 0.7 / (2 * np.pi * 40.0))


@pytest.mark.slow
def test_confusion_on_evaluation_seeds(section, config, tmp_path):
    """The evaluation seeds (8 a kind, the shipped protocol, the shipped settings) through the
    oracle: the targets (candidates named right in >= 95 % of their cases, the effects that
    are not candidates unexplained or partial in >= 90 %, clean data none in >= 95 %). The cases and
    tables are printed (``pytest -m slow -s -k evaluation``);
    benchmarks/discrepancy_fiber_confusion.py runs the same cases and writes them as JSON."""
    rows = []
    for seed in EVALUATION_SEEDS:
        rows.append(
            hidden_fiber.run_case(seed, section, config, tmp_path / f"seed{seed}", FULL_SIGNAL)
        )
        print(hidden_fiber.format_row(rows[-1]), flush=True)
    print(hidden_fiber.format_confusion(hidden_fiber.confusion(rows)))
    scores = hidden_fiber.scores(rows)
    print(json.dumps(scores, indent=1))
    assert all(score["met"] for score in scores.values()), scores


def test_oracle_allows_none_only_for_an_effect_the_baseline_absorbs():
    """``none`` for a hidden candidate's physics is right only when the baseline's held-out misfit
    on the noise-free recording is within the tolerance's excess (0.46 noise SDs for 0.1)."""
    row = {
        "kind": "series_elastic_nonlinearity",
        "verdict": "none",
        "cause": "none",
        "absorbed_within_sds": 0.458,
    }
    assert hidden_fiber.check({**row, "noise_free_misfit_sds": 0.30}) == []
    assert hidden_fiber.check({**row, "noise_free_misfit_sds": 0.60})
    assert hidden_fiber.check(row)  # not measured: none is wrong
    assert hidden_fiber.check({**row, "kind": "force_rundown", "noise_free_misfit_sds": 0.9})


@pytest.mark.slow
def test_noise_free_misfit_tells_an_absorbed_effect_from_a_visible_one(section, config, tmp_path):
    """The oracle's absorbed-effect measure on two exponential series elements of the short
    protocol (development seeds): the calibrated baseline absorbs the one of seed 5010 to 0.30
    noise SDs (the stage answers none) and leaves 0.62 of the one of seed 5002 (the stage names
    it); a clean muscle (seed 5000) is left at 0.15."""
    settings = hidden_fiber.stage_settings(config)
    measured = {}
    for seed in (5000, 5002, 5010):
        case = draw_case(seed, section, SHORT_SIGNAL)
        data = hidden_fiber.read_papillary(*effects.write_case(case, tmp_path / f"seed{seed}"))
        law = hidden_fiber.calibrate(
            data,
            law_from_config(config["fiber"]["law"], "config/config.yaml", "fiber.law"),
            hidden_fiber.CalibrationSettings.from_config(config["fiber"]),
        ).law
        measured[seed] = hidden_fiber.noise_free_misfit(
            case, data, law, settings, tmp_path / f"clean{seed}"
        )
    within = settings.selection.verdict.structured_rms_within_noise
    assert measured[5000] < measured[5010] < within < measured[5002], measured


@pytest.mark.slow
@pytest.mark.parametrize("seed", hidden_fiber.COVERAGE_SEEDS)
def test_relaxation_delay_coverage_seed(seed, section, config, tmp_path, record_property):
    """The fibre's coverage study: one coverage case (:func:`hidden_fiber.run_coverage_case`), its
    row recorded for benchmarks/discrepancy_coverage.py --family fiber, which tabulates the
    coverage."""
    row = hidden_fiber.run_coverage_case(seed, section, config, tmp_path)
    record_property("case", json.loads(json.dumps(row, default=lambda value: value.item())))
    assert "ci95" in row, row  # the delay was fitted (the coverage itself is the benchmark's)
