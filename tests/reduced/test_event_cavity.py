"""The project's 0D ventricle against an independent code of the same equations.

:mod:`cardiocal.synth.cavity_truth` integrates them phase by phase by adaptive Radau with exact
valve events; :mod:`cardiocal.reduced.cavity0d` by BDF2 with one Newton iteration for all unknowns
and piecewise-linear valves. The project's beat converges to the other's as its step shrinks.
"""

from __future__ import annotations

import numpy as np
import pytest

from cardiocal.reduced.cavity0d import run_cavity


def test_the_bdf2_beat_converges_to_the_independent_codes(paper_beat):
    """Over the whole beat, the project's volume and pressure approach the event-driven code's as
    the step halves (2, 1, 0.5 ms), at an order of about 1.7 (the valves' laws have kinks, so BDF2
    falls short of 2), to 2e-4 of the stroke volume and 8e-4 of the peak pressure at 0.5 ms."""
    section, law, beat = paper_beat
    stroke = beat.volume_m3.max() - beat.volume_m3.min()
    errors = []
    for step in (2e-3, 1e-3, 5e-4):
        result = run_cavity(dict(section, time_step_s=step), law)
        volume = np.interp(beat.time_s, result.time_s, result.volume_m3)
        pressure = np.interp(beat.time_s, result.time_s, result.ventricular_pressure_pa)
        errors.append(
            (
                np.abs(volume - beat.volume_m3).max() / stroke,
                np.abs(pressure - beat.ventricular_pressure_pa).max()
                / beat.ventricular_pressure_pa.max(),
            )
        )
    errors = np.array(errors)
    orders = np.log2(errors[:-1] / errors[1:])
    assert np.all(orders[:, 0] > 1.4), errors  # volume
    assert np.all(orders[:, 1] > 0.5), (
        errors
    )  # pressure (sampled where it jumps at the valve events)
    assert errors[-1, 0] < 2.5e-4 and errors[-1, 1] < 1e-3, errors
    metrics = run_cavity(dict(section, time_step_s=5e-4), law).metrics()
    for key in ("edv_m3", "esv_m3", "peak_pressure_pa"):
        assert metrics[key] == pytest.approx(beat.metrics()[key], rel=1e-4), key


def test_the_pericardial_restraint_agrees_with_the_independent_code(paper_beat):
    """The restraint (a candidate of the model) in both codes: the BDF2 beat at 0.5 ms and the
    event-driven one agree in EDV, ESV and peak pressure to 1e-4, and the restraint does act (the
    end-diastolic volume falls by 2 %, a hundred times the agreement)."""
    import dataclasses

    from cardiocal.reduced.cavity0d import PericardialRestraint, cavity_from_config
    from cardiocal.synth.cavity_truth import event_cavity_from_config, simulate_event_loop

    section, law, free = paper_beat
    section = dict(
        section,
        time_step_s=5e-4,
        pericardial_restraint={"stiffness_pa": 900.0, "free_volume_m3": 1.1e-4},
    )
    sphere, valves, windkessel, atrial = cavity_from_config(section)
    assert sphere.restraint == PericardialRestraint(900.0, 1.1e-4)
    model = event_cavity_from_config(section, law)
    event = simulate_event_loop(
        model, float(section["initial_arterial_pressure_pa"]), 1e-3, rtol=1e-6
    ).metrics()
    ours = run_cavity(section, law).metrics()
    for key in ("edv_m3", "esv_m3", "peak_pressure_pa"):
        assert ours[key] == pytest.approx(event[key], rel=1e-4), key
    assert ours["edv_m3"] < 0.99 * free.metrics()["edv_m3"]
    assert (
        dataclasses.replace(sphere, restraint=PericardialRestraint()).external_pressure_pa(0.01)
        == 0.0
    )


def test_a_regurgitant_orifice_empties_the_closed_ventricle_by_bernoullis_law(config):
    """With the hidden effect's orifice (8 mm^2) no closed-mitral phase is isovolumic: the volume
    the ventricle loses with both valves closed is the orifice law's regurgitant volume,
    int A_eff sqrt(2 (Pv - Pat) / rho) dt over those phases (to 2 %, trapezoids on the 1 ms
    samples), the beat stays periodic, and the stroke grows by the leak (the ejected volume alone
    does not)."""
    import dataclasses

    from cardiocal.synth.cavity_effects import draw_case, simulate_case
    from cardiocal.synth.cavity_truth import (
        ISOVOLUMIC_CONTRACTION,
        ISOVOLUMIC_RELAXATION,
        MitralOrifice,
    )

    clean = draw_case(0, config, "none")
    orifice = MitralOrifice(8e-6)
    leaky = simulate_case(
        dataclasses.replace(clean, truth=dataclasses.replace(clean.truth, mitral_orifice=orifice))
    )
    t, V = leaky.time_s, leaky.volume_m3
    assert abs(V[-1] - V[0]) < 1e-4 * V.max()
    closed = np.isin(leaky.phase, (ISOVOLUMIC_CONTRACTION, ISOVOLUMIC_RELAXATION))
    flow = orifice.area_m2 * np.sqrt(
        2.0
        * np.clip(leaky.ventricular_pressure_pa - leaky.atrial_pressure_pa, 0.0, None)
        / orifice.blood_density_kg_m3
    )
    both = closed[1:] & closed[:-1]
    lost = -np.sum(np.diff(V)[both])
    regurgitant = np.sum((0.5 * (flow[1:] + flow[:-1]) * np.diff(t))[both])
    assert regurgitant > 1e-6 and lost == pytest.approx(regurgitant, rel=0.02)
    plain = simulate_case(clean)
    assert (V.max() - V.min()) > (plain.volume_m3.max() - plain.volume_m3.min()) + 0.5 * regurgitant
