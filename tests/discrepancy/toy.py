"""A toy model family for testing the discrepancy method: relaxation curves y = L exp(-t / tau).

Conditions are loads L; the baseline fits tau. Candidates:
- ``load_dependent_decay``: tau -> tau (1 + beta (L - 1)) (the decay depends on the load);
- ``time_offset``: the recorder's clock is late by delta: y(t) -> y(t - delta);
- ``gain_nonlinearity``: the sensor reads y (1 + gamma y).
"""

from __future__ import annotations

import numpy as np

from cardiocal.discrepancy import Candidate, Parameter, registry
from cardiocal.discrepancy.selection import ProblemDefaults

TIME_S = np.linspace(0.0, 3.0, 60)
LOADS = {"L05": 0.5, "L08": 0.8, "L10": 1.0, "L13": 1.3, "L16": 1.6, "L20": 2.0}
NOISE = 0.01

CANDIDATES = registry(
    Candidate(
        "load_dependent_decay",
        "the decay time depends on the load",
        (Parameter("beta", "1", -0.8, 0.8, 0.0, 0.1),),
    ),
    Candidate(
        "time_offset",
        "the recorder's clock lags the stimulus",
        (Parameter("delta_s", "s", -0.3, 0.3, 0.0, 0.05),),
    ),
    Candidate(
        "gain_nonlinearity",
        "the sensor gain depends on the signal",
        (Parameter("gamma", "1", -0.5, 0.5, 0.0, 0.05),),
    ),
)


def model(
    tau_s: float, load: float, candidate: str | None = None, value: float = 0.0
) -> np.ndarray:
    tau = tau_s * (1 + value * (load - 1)) if candidate == "load_dependent_decay" else tau_s
    time = TIME_S - value if candidate == "time_offset" else TIME_S
    y = load * np.exp(-np.clip(time, 0, None) / tau)
    return y * (1 + value * y) if candidate == "gain_nonlinearity" else y


class ToyProblem(ProblemDefaults):
    base_parameters = (Parameter("tau_s", "s", 0.1, 5.0, 0.7, 0.5),)
    candidates = CANDIDATES
    conditions = tuple(LOADS)
    folds = tuple(
        (
            tuple(c for i, c in enumerate(LOADS) if i % 2 != k),
            tuple(c for i, c in enumerate(LOADS) if i % 2 == k),
        )
        for k in (0, 1)
    )

    def __init__(self, data: dict[str, np.ndarray]):
        self.data = data
        self.noise_sd = {c: NOISE for c in LOADS}

    def residuals(self, base, candidate, extension, conditions):
        name = candidate.name if candidate else None
        value = float(extension[0]) if candidate else 0.0
        return {c: model(base[0], LOADS[c], name, value) - self.data[c] for c in conditions}


def synthesize(
    seed: int, hidden: str | None, value: float, tau_s: float = 1.2
) -> dict[str, np.ndarray]:
    rng = np.random.default_rng(seed)
    return {
        c: model(tau_s, load, hidden, value) + rng.normal(0, NOISE, TIME_S.size)
        for c, load in LOADS.items()
    }


def drift(load: float, slope_per_s: float) -> np.ndarray:
    """An effect that is not a candidate: the recorder's baseline drifts, y -> y + slope t."""
    return slope_per_s * TIME_S * np.ones_like(load)


def synthesize_with_drift(
    seed: int, hidden: str | None, value: float, slope_per_s: float, tau_s: float = 1.2
) -> dict[str, np.ndarray]:
    """:func:`synthesize` plus a baseline drift (:func:`drift`) on every condition."""
    data = synthesize(seed, hidden, value, tau_s)
    return {c: y + drift(LOADS[c], slope_per_s) for c, y in data.items()}


def library(series: dict[str, np.ndarray], data: dict[str, np.ndarray]):
    """Terms of the toy's discovery library from the model (data + residual): time, the model's
    signal, its rate, its square, load x signal, time x signal, and a constant."""
    from cardiocal.discrepancy.discovery import Library, Term

    terms = (
        Term("time", "a term proportional to the time", "1/s"),
        Term("signal", "a term proportional to the model signal", "1"),
        Term("rate", "a term proportional to the model signal's rate", "s"),
        Term("signal_squared", "a term in the square of the signal", "1"),
        Term("load_signal", "the signal times the load", "1"),
        Term("time_signal", "the signal times the time", "1/s"),
        Term("constant", "a constant offset", "1"),
    )
    values = {}
    for name, residual in series.items():
        y = data[name] + residual
        values[name] = np.column_stack(
            [TIME_S, y, np.gradient(y, TIME_S), y**2, LOADS[name] * y, TIME_S * y, np.ones_like(y)]
        )
    return Library(terms, values, {name: name for name in series})
