"""The compiled twitch (cardiocal.reduced.fiber1d_compiled) restates the law objects exactly.

Its residual, Jacobian and clamp-reaction gradient equal those of ``fiber1d._Stepper`` at random
states for the baseline and every law extension it knows, in both tip conditions; whole protocols
(events, isotonic phase, re-clamp, batched parameters) agree with the law-object path to 1e-7 of
each trace's peak (measured: at most 7e-9 in force, 2e-10 in length). They differ only where the
Newton iterations stop, per twitch there and on the slowest twitch of the batch here, within the
Newton tolerance (1e-5 of each unknown's scale); the force noise of the shipped twitches is about
1e-3 of the peak. A law it does not know runs on the law objects.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from cardiocal.muscle import TwitchContext
from cardiocal.muscle.batch import with_parameters
from cardiocal.muscle.extensions import (
    LengthDependentActivation,
    NonlinearSeriesElement,
    PreloadDependentRelaxation,
)
from cardiocal.reduced import ISOMETRIC_CONTRACTION, ISOTONIC, Fiber, Protocol, simulate_twitches
from cardiocal.reduced.fiber1d import _Stepper
from cardiocal.reduced.fiber1d_compiled import compiled_arguments, compiled_residual

PRELOAD_N = np.repeat([0.003, 0.010], 4)
AFTERLOAD_N = np.tile([0.006, 0.012, 0.02, np.inf], 2)


def variants(law):
    activation = {
        f.name: getattr(law.activation, f.name) for f in dataclasses.fields(law.activation)
    }
    count = PRELOAD_N.size
    return {
        "baseline": law,
        "batched": with_parameters(
            law,
            {
                "crossbridge.k0_pa": np.linspace(4e4, 7e4, count),
                "crossbridge.n0[1]": np.linspace(0.4, 0.7, count),
                "relaxation.m0[0]": np.linspace(1.2, 2.4, count),
            },
        ),
        "preload_dependent_relaxation": dataclasses.replace(
            law,
            activation=PreloadDependentRelaxation(
                **activation, delay_s_per_strain=np.linspace(-0.1, 0.2, count)
            ),
        ),
        "length_dependent_activation": dataclasses.replace(
            law,
            activation=LengthDependentActivation(
                **activation, sensitivity=np.linspace(-2.0, 3.0, count)
            ),
        ),
        "series_elastic_nonlinearity": dataclasses.replace(
            law,
            series=NonlinearSeriesElement(
                law.series.Es_pa, law.series.mu_pa_s, stiffening=np.linspace(-20.0, 60.0, count)
            ),
        ),
    }


@pytest.mark.parametrize(
    "name",
    [
        "baseline",
        "batched",
        "preload_dependent_relaxation",
        "length_dependent_activation",
        "series_elastic_nonlinearity",
    ],
)
@pytest.mark.parametrize("phase", [ISOMETRIC_CONTRACTION, ISOTONIC])
def test_compiled_residual_equals_the_law_objects(law, fiber, name, phase):
    extended = variants(law)[name]
    count = PRELOAD_N.size
    strain_p = np.linspace(0.3, 0.45, count)
    y_preload = np.full(count, 1.7e-3)
    context = TwitchContext(PRELOAD_N, AFTERLOAD_N, strain_p)
    stepper = _Stepper(extended, fiber, context, y_preload)
    parameters, n0_x, n0_v, m0_x, m0_v = compiled_arguments(
        extended, 1, strain_p, AFTERLOAD_N, y_preload
    )
    rng = np.random.default_rng(3)
    X = np.column_stack(
        [
            1.7e-3 + 1e-4 * rng.normal(size=count),
            1e-3 * rng.normal(size=count),
            0.3 + 0.15 * rng.random(count),
            3e4 * rng.random(count),
            1.2e4 * rng.random(count),
            1.0 + rng.random(count),
        ]
    )
    c0, H = np.full(count, 1500.0), -1000.0 * X * (1 + 0.01 * rng.normal(size=X.shape))
    time_s = 0.01 + 0.2 * rng.random(count)
    phases = np.full(count, phase)
    afterload = np.where(np.isinf(AFTERLOAD_N), 0.05, AFTERLOAD_N)
    parameters[:, -2] = afterload
    R, force, J, dforce = stepper.residual(X, c0, H, time_s, phases, afterload, np.arange(count))
    for row in range(count):
        R_c, J_c, dforce_c = np.empty(6), np.empty((6, 6)), np.empty(6)
        force_c = compiled_residual(
            X[row],
            c0[row],
            H[row],
            time_s[row],
            phase,
            parameters[row],
            n0_x,
            n0_v[row],
            m0_x,
            m0_v[row],
            fiber.length_m,
            fiber.area_m2,
            float(stepper.mass[-1]),
            R_c,
            J_c,
            dforce_c,
        )
        assert R_c == pytest.approx(R[row], rel=1e-12, abs=1e-12 * np.abs(R[row]).max())
        assert J_c == pytest.approx(J[row], rel=1e-12, abs=1e-12 * np.abs(J[row]).max())
        assert dforce_c == pytest.approx(dforce[row], rel=1e-12, abs=1e-15)
        assert force_c == pytest.approx(force[row], rel=1e-12)


@pytest.mark.parametrize(
    "name",
    [
        "baseline",
        "batched",
        "preload_dependent_relaxation",
        "length_dependent_activation",
        "series_elastic_nonlinearity",
    ],
)
def test_compiled_protocol_equals_the_law_object_protocol(law, fiber, name):
    extended = variants(law)[name]
    protocol = Protocol(PRELOAD_N, AFTERLOAD_N, 0.6, 1e-3)
    compiled, reference = (
        simulate_twitches(extended, fiber, protocol),
        simulate_twitches(extended, fiber, protocol, law_objects=True),
    )
    assert np.array_equal(compiled.phase, reference.phase)
    assert set(np.unique(reference.phase)) == {1, 2, 3}
    for field in ("length_m", "force_n", "strain", "ec", "kc_pa", "tau_c_pa", "w"):
        values, expected = getattr(compiled, field), getattr(reference, field)
        assert np.max(np.abs(values - expected)) < 1e-7 * np.max(np.abs(expected)), field


def test_a_law_it_does_not_know_runs_on_the_law_objects(law):
    @dataclasses.dataclass(frozen=True)
    class Stiffer(type(law.series)):
        pass

    strain_p, afterload, y_p = np.array([0.4]), np.array([0.01]), np.array([1e-3])
    assert compiled_arguments(law, 1, strain_p, afterload, y_p) is not None
    assert compiled_arguments(law, 3, strain_p, afterload, y_p) is None
    assert (
        compiled_arguments(
            dataclasses.replace(law, series=Stiffer(law.series.Es_pa, law.series.mu_pa_s)),
            1,
            strain_p,
            afterload,
            y_p,
        )
        is None
    )
    fiber = Fiber(5.0e-3, 1.3e-3, 1, 1000.0)
    protocol = Protocol(np.array([0.01]), np.array([0.012]), 0.3, 1e-3)
    unknown = simulate_twitches(
        dataclasses.replace(law, series=Stiffer(law.series.Es_pa, law.series.mu_pa_s)),
        fiber,
        protocol,
    )
    assert np.allclose(
        unknown.force_n, simulate_twitches(law, fiber, protocol).force_n, rtol=1e-8, atol=1e-12
    )
