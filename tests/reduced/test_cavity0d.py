"""The 0D ventricle: thin-shell statics against the exact thick sphere, the periodic cycle, bad
input."""

from __future__ import annotations

import copy
import json

import h5py
import numpy as np
import pytest
from scipy.integrate import quad

from cardiocal.errors import ConvergenceError, InputError
from cardiocal.io import Meta
from cardiocal.muscle import (
    CrossBridge,
    MuscleLaw,
    NeoHookeanPassive,
    PiecewiseLinear,
    Relaxation,
    SeriesElement,
    TwitchActivation,
    law_from_config,
)
from cardiocal.reduced.cavity0d import (
    EJECTION,
    FILLING,
    ISOVOLUMIC_CONTRACTION,
    ISOVOLUMIC_RELAXATION,
    Sphere,
    run_cavity,
    static_pressure,
)
from cardiocal.reduced.cavity_store import CavityRecord

MU = 1.0e4


def exact_thick_sphere_pressure(R0, d0, stretch):
    """Incompressible neo-Hookean thick sphere (inner A = R0 - d0/2, outer B = R0 + d0/2) whose
    mid-wall hoop stretch is ``stretch``: P = int_a^b 2 mu (l^2 - l^-4) dr / r, l = r / R(r),
    R^3 = r^3 - a^3 + A^3."""
    A, B = R0 - d0 / 2, R0 + d0 / 2
    a3 = (stretch * R0) ** 3 - R0**3 + A**3
    b = (B**3 - A**3 + a3) ** (1 / 3)

    def integrand(r):
        hoop = r / (r**3 - a3 + A**3) ** (1 / 3)
        return 2 * MU * (hoop**2 - hoop**-4) / r

    return quad(integrand, a3 ** (1 / 3), b, epsabs=0, epsrel=1e-12)[0]


def test_passive_sphere_matches_the_thick_sphere_to_the_thin_shell_error():
    law = MuscleLaw(
        NeoHookeanPassive(MU),
        SeriesElement(5e6, 0.0),
        CrossBridge(1.0, 1.0, PiecewiseLinear((0.0, 1.0), np.ones(2))),
        Relaxation(1.0, PiecewiseLinear((0.0, 1.0), np.ones(2))),
        TwitchActivation(1.0, 1.0, 0.0, 1.0),
    )
    errors = []
    for ratio in (0.2, 0.1, 0.05):
        R0, d0 = 0.025, 0.025 * ratio
        worst = 0.0
        for stretch in (1.05, 1.2, 1.4):
            exact = exact_thick_sphere_pressure(R0, d0, stretch)
            thin = float(static_pressure(law, Sphere(R0, d0), (stretch - 1.0) * R0))
            worst = max(worst, abs(thin - exact) / exact)
        errors.append(worst)
        assert worst < ratio**2, (ratio, worst)
    rates = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert np.all(rates > 1.8), rates  # the thin-shell error falls like (d0/R0)^2


@pytest.fixture()
def quick(config):
    """The shipped cavity0d section with a coarser step and tolerance (a fast periodic cycle)."""
    section = copy.deepcopy(config["cavity0d"])
    section.update(time_step_s=0.004, steady_tolerance=1e-3)
    return section, law_from_config(config["fiber"]["law"])


def test_periodic_cycle_balances_volumes_and_phases(quick, tmp_path):
    section, law = quick
    result = run_cavity(section, law)
    record = CavityRecord.of(result)
    record.write(tmp_path / "paper.h5", tmp_path / "paper.json", Meta(params=section))
    metrics = record.metrics
    back = CavityRecord.read(tmp_path / "paper.h5", tmp_path / "paper.json")
    assert back.metrics == metrics and np.array_equal(back.phase, result.phase)
    for name, values in back.traces.items():
        np.testing.assert_array_equal(values, getattr(result, name))
    assert (
        set(json.loads((tmp_path / "paper.json").read_text()))
        >= set(metrics)
        == {
            "edv_m3",
            "esv_m3",
            "stroke_volume_m3",
            "ejection_fraction",
            "peak_pressure_pa",
            "end_diastolic_pressure_pa",
            "stroke_work_j",
            "period_s",
            "cycles_to_steady_state",
        }
    )
    with h5py.File(tmp_path / "paper.h5", "r") as handle:
        for name in (
            "time_s",
            "volume_m3",
            "outflow_m3_s",
            "ventricular_pressure_pa",
            "arterial_pressure_pa",
            "distal_pressure_pa",
            "atrial_pressure_pa",
            "phase",
        ):
            assert handle[name].shape == result.time_s.shape and "units" in handle[name].attrs
    assert 1 < result.cycles_to_steady_state < section["max_cycles"]
    assert result.cycle_changes[-1] < section["steady_tolerance"] <= max(result.cycle_changes)
    V = result.volume_m3
    assert abs(V[-1] - V[0]) / V[0] < section["steady_tolerance"]
    dt = np.diff(result.time_s)
    filled = np.sum(0.5 * (result.mitral_flow_m3_s[1:] + result.mitral_flow_m3_s[:-1]) * dt)
    ejected = np.sum(0.5 * (result.aortic_flow_m3_s[1:] + result.aortic_flow_m3_s[:-1]) * dt)
    assert abs(filled - ejected) / ejected < 0.02
    assert abs(ejected - (V.max() - V.min())) / ejected < 0.05
    # no flow through a closed valve
    pv, par, pat = (
        result.ventricular_pressure_pa,
        result.arterial_pressure_pa,
        result.atrial_pressure_pa,
    )
    assert np.all(result.aortic_flow_m3_s[pv <= par] == 0.0)
    assert np.all(result.mitral_flow_m3_s[pv >= pat] == 0.0)
    assert not np.any((result.aortic_flow_m3_s > 0) & (result.mitral_flow_m3_s > 0))
    # the four phases in physiological order, each once per beat
    order = [int(p) for p in result.phase[np.r_[0, np.flatnonzero(np.diff(result.phase)) + 1]]]
    cycle = [FILLING, ISOVOLUMIC_CONTRACTION, EJECTION, ISOVOLUMIC_RELAXATION]
    start = cycle.index(order[0])
    expected = (cycle[start:] + cycle[:start]) * 2
    assert order == expected[: len(order)] and len(order) >= 4, order
    assert 0.1 < metrics["ejection_fraction"] < 0.9 and metrics["stroke_work_j"] > 0
    assert metrics["peak_pressure_pa"] > np.max(par) * 0.99


def test_non_periodic_atrial_pressure(quick):
    section, law = quick
    section["atrial_pressure"] = {"time_s": [0.0, 0.5, 0.8], "pressure_pa": [300.0, 700.0, 400.0]}
    with pytest.raises(InputError) as error:
        run_cavity(section, law, "config.yaml")
    assert (
        "cavity0d.atrial_pressure" in str(error.value)
        and "periodic" in str(error.value)
        and "\n" not in str(error.value)
    )


@pytest.mark.parametrize("field", ["Cp_m3_per_pa", "Rd_pa_s_m3"])
def test_negative_compliance_or_resistance(quick, field):
    section, law = quick
    section["circulation"][field] = -abs(section["circulation"][field])
    with pytest.raises(InputError) as error:
        run_cavity(section, law, "config.yaml")
    assert f"cavity0d.circulation.{field}" in str(error.value) and "\n" not in str(error.value)


def test_no_steady_state_within_the_allowed_cycles(quick):
    section, law = quick
    section["max_cycles"] = 2
    with pytest.raises(ConvergenceError) as error:
        run_cavity(section, law, "config.yaml")
    assert "cavity0d.max_cycles" in str(error.value) and "\n" not in str(error.value)


def test_cycle_metrics_converge_in_the_time_step(quick):
    section, law = quick
    metrics = {}
    for dt in (0.008, 0.004, 0.002):
        section["time_step_s"] = dt
        metrics[dt] = run_cavity(section, law).metrics()
    for key in ("stroke_volume_m3", "peak_pressure_pa", "stroke_work_j"):
        coarse = abs(metrics[0.008][key] - metrics[0.002][key])
        fine = abs(metrics[0.004][key] - metrics[0.002][key])
        # within the periodicity tolerance (1e-3) the beat does not depend on the step
        assert fine < 5e-3 * abs(metrics[0.002][key]) and coarse < 1e-2 * abs(
            metrics[0.002][key]
        ), (key, coarse, fine)


def _cavities(law, section):
    """The compiled and the law-object cavity of the configured set (activation made periodic)."""
    import dataclasses

    from cardiocal.muscle import TwitchContext, with_parameters
    from cardiocal.reduced.cavity0d import (
        PeriodicActivation,
        _Cavity,
        _CompiledCavity,
        cavity_from_config,
        cavity_stepper,
    )

    sphere, valves, windkessel, atrial = cavity_from_config(section)
    law = with_parameters(law, {"crossbridge.sigma0_pa": float(section["sigma0_pa"])})
    law = dataclasses.replace(
        law, activation=PeriodicActivation(law.activation, section["period_s"])
    )
    context = TwitchContext(np.array([np.nan]), np.array([np.nan]), np.array([0.1]))
    args = (law, sphere, valves, windkessel, atrial, section["period_s"], context)
    compiled, reference = cavity_stepper(*args), cavity_stepper(*args, law_objects=True)
    assert isinstance(compiled, _CompiledCavity) and isinstance(reference, _Cavity)
    return compiled, reference, args


@pytest.mark.parametrize("law_set", ["paper", "calibrated-like", "regurgitant"])
def test_compiled_residual_equals_the_law_objects(quick, law_set):
    """The compiled residual restates the baseline law: it must equal the law objects' residual at
    random states over two beats, with both valves open and closed and ec inside and outside the
    knots (and with a leaking mitral valve)."""
    from cardiocal.muscle import with_parameters

    section, law = quick
    if law_set == "regurgitant":
        section["valves"]["mitral_regurgitant_conductance_m3_per_pa_s"] = 2e-9
    if law_set == "calibrated-like":  # other values of every kind of parameter, curves included
        law = with_parameters(law, {
            "passive.C1": 0.9, "passive.C3": 2.0, "series.mu_pa_s": 37.0, "crossbridge.k0_pa": 8e4,
            "crossbridge.n0[1]": 0.3, "relaxation.m0[0]": 3.0, "activation.onset_s": 0.03,
            "activation.ramp_s": 0.005,
        })  # fmt: skip
    compiled, reference, _ = _cavities(law, section)
    rng = np.random.default_rng(6)
    n = 400
    R0 = section["geometry"]["radius_m"]
    X = np.column_stack([
        rng.uniform(-0.05, 0.4, n) * R0, rng.normal(0, 0.05, n), rng.uniform(-0.1, 0.55, n),
        rng.uniform(0, 5e4, n), rng.uniform(-1e4, 1e5, n), rng.uniform(0.5, 2.0, n),
        rng.uniform(5e3, 1.5e4, n), rng.uniform(4e3, 1.2e4, n), rng.uniform(0, 1.6e4, n),
    ])  # fmt: skip
    Xdot = rng.normal(0, 1, (n, 9)) * np.array([0.05, 5.0, 5.0, 1e5, 1e6, 10.0, 1e5, 1e4, 0.0])
    times = rng.uniform(0, 2 * section["period_s"], n)
    worst = 0.0
    for t in np.unique(
        np.r_[times, 0.01, 0.16, 0.5, 0.62, 0.8]
    ):  # the activation ramps, the atrial kinks, the period
        rows = slice(None) if t not in times else times == t
        R_law, out_law, in_law = reference.residual(X[rows], Xdot[rows], t)
        R_c, out_c, in_c = compiled.residual(X[rows], Xdot[rows], t)
        np.testing.assert_allclose(out_c, out_law, rtol=1e-13, atol=0)
        np.testing.assert_allclose(in_c, in_law, rtol=1e-13, atol=0)
        worst = max(worst, float(np.max(np.abs(R_c - R_law) / (1.0 + np.abs(R_law)))))
    assert worst < 1e-11, worst
    # the sample mixes open and closed valves (a leaking mitral valve passes flow back instead of
    # none)
    q_out, q_in = reference.residual(X, Xdot, 0.3)[1:]
    closed = (q_out == 0) & (q_in == 0) if law_set != "regurgitant" else (q_out == 0) & (q_in < 0)
    assert np.any(q_out > 0) and np.any(q_in > 0) and np.any(closed)


@pytest.mark.parametrize("distal_compliance", [8.0e-8, 2.0e-7])
def test_the_accelerated_periodic_state_is_the_plain_one_in_fewer_beats(quick, distal_compliance):
    """With a long distal time constant (Rd Cd = 6.6 and 16.5 s against the paper's 1.5 s), the
    Newton step on the distal Windkessel's slow mode after every beat reaches a tolerance of 1e-6
    in at most a quarter of the beats the plain iteration needs, and its beat is the plain
    iteration's run to 1e-11 within a tenth of the PV catheter's noise (4 Pa, 0.03 mL, 4 Pa in Pd).
    The fixed-step map has neighbouring periodic states 3.8 Pa apart in the first steps of the beat,
    which both iterations reach (the plain one from the paper's Cd), so closer agreement is not a
    property of the acceleration."""
    section, law = quick
    section.update(time_step_s=0.002, steady_tolerance=1e-11, max_cycles=3000)
    section["circulation"]["Cd_m3_per_pa"] = distal_compliance
    reference = run_cavity(section, law)
    section["steady_tolerance"] = 1e-6
    plain = run_cavity(section, law)
    accelerated = run_cavity(section, law, accelerate=True)
    assert accelerated.cycles_to_steady_state <= plain.cycles_to_steady_state / 4
    for name, tolerance in (
        ("volume_m3", 3e-8),
        ("ventricular_pressure_pa", 4.0),
        ("distal_pressure_pa", 4.0),
    ):
        assert np.max(np.abs(getattr(accelerated, name) - getattr(reference, name))) <= tolerance, (
            name
        )


def test_a_regurgitant_mitral_valve_returns_its_leak_to_the_atrium(quick):
    """With G_reg > 0 the closed mitral valve passes G_reg (Pv - Pat) back, on both paths: the beat
    still balances its volume (inflow - outflow integrates to zero), the leak is the law's at every
    step, and the ventricle's stroke (EDV - ESV) is the forward ejection plus the regurgitant
    volume."""
    section, law = quick
    section["time_step_s"] = 0.004
    conductance = 2e-9
    section["valves"]["mitral_regurgitant_conductance_m3_per_pa_s"] = conductance
    compiled, reference = run_cavity(section, law), run_cavity(section, law, law_objects=True)
    # the two Newton stops (1e-9 and 1e-7 of each unknown's scale, 1e4 Pa for the pressures) leave
    # up to ~1e-5 Pa between the paths' pressures, G_reg times that in the leak
    for name, tolerance in (
        ("volume_m3", 1e-9),
        ("ventricular_pressure_pa", 1e-9),
        ("mitral_flow_m3_s", 1e-8),
    ):
        a, b = getattr(compiled, name), getattr(reference, name)
        assert np.max(np.abs(a - b)) <= tolerance * np.max(np.abs(b)), name
    r = compiled
    leak = r.ventricular_pressure_pa > r.atrial_pressure_pa
    np.testing.assert_allclose(
        r.mitral_flow_m3_s[leak],
        -conductance * (r.ventricular_pressure_pa - r.atrial_pressure_pa)[leak],
        rtol=1e-12,
    )
    dt = np.diff(r.time_s)

    def integral(q):
        return float(np.sum(0.5 * (q[1:] + q[:-1]) * dt))

    regurgitant = -integral(np.minimum(r.mitral_flow_m3_s, 0.0))
    forward = integral(r.aortic_flow_m3_s)
    assert regurgitant > 0.05 * forward
    assert abs(integral(r.mitral_flow_m3_s) - forward) < 0.02 * forward
    stroke = r.volume_m3.max() - r.volume_m3.min()
    assert abs(stroke - (forward + regurgitant)) < 0.05 * stroke


@pytest.mark.parametrize("restraint_pa", [0.0, 900.0])
def test_compiled_beat_equals_the_law_object_beat(quick, restraint_pa):
    """Same scheme and equations (without and with a pericardial restraint), a simplified Newton
    iteration stopped at 1e-9 against a full one at 1e-7: the periodic beats of the two paths agree
    to 1e-9 of each trace's largest value."""
    section, law = quick
    section["time_step_s"] = 0.008
    section["pericardial_restraint"] = {"stiffness_pa": restraint_pa, "free_volume_m3": 1.1e-4}
    compiled = run_cavity(section, law)
    reference = run_cavity(section, law, law_objects=True)
    assert compiled.cycles_to_steady_state == reference.cycles_to_steady_state
    np.testing.assert_allclose(compiled.cycle_changes, reference.cycle_changes, rtol=1e-6)
    for name in (
        "volume_m3",
        "ventricular_pressure_pa",
        "arterial_pressure_pa",
        "distal_pressure_pa",
        "aortic_flow_m3_s",
        "mitral_flow_m3_s",
    ):
        a, b = getattr(compiled, name), getattr(reference, name)
        assert np.max(np.abs(a - b)) <= 1e-9 * np.max(np.abs(b)), name
    np.testing.assert_array_equal(compiled.phase, reference.phase)


def test_an_extension_of_the_law_runs_on_the_law_objects(quick):
    """A component the compiled residual does not restate (here a length-dependent activation, with
    a sensitivity) takes the law-object path; with its parameter at zero it gives the baseline
    beat."""
    import dataclasses

    from cardiocal.muscle.extensions import LengthDependentActivation
    from cardiocal.reduced.cavity0d import _Cavity, cavity_stepper

    section, law = quick
    section["time_step_s"] = 0.008
    a = law.activation
    for sensitivity in (0.0, 2.0):
        extended = dataclasses.replace(
            law,
            activation=LengthDependentActivation(
                a.k_atp_per_s, a.k_rs_per_s, a.onset_s, a.duration_s, a.ramp_s, sensitivity
            ),
        )
        args = list(_cavities(law, section)[2])
        args[0] = dataclasses.replace(
            args[0], activation=dataclasses.replace(args[0].activation, beat=extended.activation)
        )
        assert isinstance(cavity_stepper(*args), _Cavity)
        if sensitivity == 0.0:
            zero = run_cavity(section, extended).metrics()
            baseline = run_cavity(section, law).metrics()
            for key in (
                "stroke_volume_m3",
                "peak_pressure_pa",
                "stroke_work_j",
                "cycles_to_steady_state",
            ):
                assert zero[key] == pytest.approx(baseline[key], rel=1e-9), key
        else:
            assert run_cavity(section, extended).metrics()["stroke_volume_m3"] != pytest.approx(
                run_cavity(section, law).metrics()["stroke_volume_m3"], rel=1e-3
            )


@pytest.mark.parametrize("change", [{"time_step_s": 0.1}, {"sigma0_pa": 1e12}])
def test_newton_failure_is_a_one_line_error_on_both_paths(quick, change):
    """A step Newton cannot solve (8 steps a beat; an overflowing active stress, non-finite
    residuals) raises ConvergenceError naming the time, at the same step on the compiled and the
    law-object path."""
    section, law = quick
    section.update(change)
    messages = []
    for law_objects in (False, True):
        with pytest.raises(ConvergenceError) as error, np.errstate(all="ignore"):
            run_cavity(section, law, law_objects=law_objects)
        messages.append(str(error.value))
    assert (
        messages[0] == messages[1]
        and "Newton did not converge at t = " in messages[0]
        and "\n" not in messages[0]
    ), messages


def test_the_cavity_store_names_a_missing_or_poisoned_trace(quick, tmp_path):
    """The forward run's store reads back what it wrote; a trace missing from the HDF5 file, or one
    holding a NaN, is a one-line error naming the file and the dataset."""
    section, law = quick
    record = CavityRecord.of(run_cavity(section, law))
    record.write(tmp_path / "paper.h5", tmp_path / "paper.json", Meta(params=section))
    with h5py.File(tmp_path / "paper.h5", "a") as handle:
        del handle["volume_m3"]
    with pytest.raises(InputError, match=r"paper.h5: volume_m3: missing dataset") as error:
        CavityRecord.read(tmp_path / "paper.h5", tmp_path / "paper.json")
    assert "\n" not in str(error.value)
    record.traces["volume_m3"][3] = np.nan
    record.write(tmp_path / "nan.h5", tmp_path / "nan.json", Meta(params=section))
    with pytest.raises(InputError, match=r"nan.h5: volume_m3: must be a finite 1-D series"):
        CavityRecord.read(tmp_path / "nan.h5", tmp_path / "nan.json")


def test_the_rest_state_balances_the_pressure_or_says_there_is_none(quick):
    """The passive sphere's rest state at the atrial pressure balances it (wall plus restraint
    pressure equal to it); a pressure no state between the stress-free and the doubled radius holds
    (here a suction) is a one-line ConvergenceError, which a fit treats as a set it cannot run."""
    from cardiocal.reduced.cavity0d import cavity_from_config, rest_displacement_m

    section, law = quick
    sphere = cavity_from_config(section)[0]
    y = rest_displacement_m(law, sphere, 300.0)
    assert 0.0 < y < sphere.radius_m
    assert float(static_pressure(law, sphere, y)) == pytest.approx(300.0, rel=1e-9)
    with pytest.raises(ConvergenceError, match="no rest state of the passive sphere") as error:
        rest_displacement_m(law, sphere, -50.0)
    assert "\n" not in str(error.value)
