"""Seeded hidden-effect generator for testing the fibre discrepancy stage (issue 9).

From a seed it draws one hidden effect among the fibre candidates of
:mod:`cardiocal.discrepancy.fiber` (or none) with a magnitude in a range a lab could meet, simulates
the papillary protocol of :mod:`cardiocal.synth.papillary` (isometric twitch and afterloaded
twitches at fractions of the isometric peak, two preloads) with the truth's base law *plus* that
effect on a fine time step, samples it at the lab's rate, adds Gaussian noise at the shipped level
and writes ``twitches.csv`` and ``specimen.yaml`` in the documented formats (data/raw/README.md).

Ranges (:data:`RANGES`):
- ``preload_dependent_relaxation``: 0.05-0.2 s per unit preload strain, i.e. relaxation 12-48 ms
  later at a 3 mN than at a 10 mN preload (the paper's Fig 3(d) shows tens of ms);
- ``series_elastic_nonlinearity``: stiffening 60-200, the series modulus 1.8-4 times Es at the
  peak series strain (~0.006): within the spread of quick-release estimates;
- ``transducer_lag``: 3-10 ms, a low-pass filtered force channel;
- ``length_dependent_activation``: sensitivity 1.5-4 (binding 30-60 % slower at the low preload).

:func:`run_hidden_case` writes one seeded case, runs the stage's analysis on it and checks what
issue 9 asks of it; :mod:`cardiocal.discrepancy.confusion` tabulates hidden against named causes
over many cases (with :data:`LABELS`: the slow test and ``benchmarks/discrepancy_fiber_confusion.py``).
"""

from __future__ import annotations

import csv
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from cardiocal.calibrate.papillary_data import read_papillary
from cardiocal.discrepancy.fiber import FiberAnalysis, FiberDiscrepancySettings, analyse_fiber, fiber_candidates
from cardiocal.io import atomic_path
from cardiocal.muscle.config import law_from_config
from cardiocal.reduced.fiber1d import Fiber, Protocol, simulate_twitches

RANGES: dict[str, tuple[float, float]] = {
    "preload_dependent_relaxation": (0.05, 0.2),
    "series_elastic_nonlinearity": (60.0, 200.0),
    "transducer_lag": (0.003, 0.010),
    "length_dependent_activation": (1.5, 4.0),
}
#: the draw cycles through "none" and the candidates so that every kind appears in any 5 seeds
KINDS: tuple[str | None, ...] = (None, *RANGES)
#: short signals of the seeded test cases: two preloads, an isometric and three afterloaded twitches each
TEST_SIGNAL: dict[str, Any] = {"afterload_fractions": (0.2, 0.5, 0.8), "duration_s": 0.4}


@dataclass(frozen=True)
class HiddenEffect:
    cause: str | None
    parameter: str | None
    value: float


def draw(seed: int) -> HiddenEffect:
    """The hidden effect of ``seed``: kind ``KINDS[seed % 5]``, magnitude uniform in its range."""
    cause = KINDS[seed % len(KINDS)]
    if cause is None:
        return HiddenEffect(None, None, 0.0)
    low, high = RANGES[cause]
    value = float(np.random.default_rng(seed).uniform(low, high))
    (parameter,) = fiber_candidates()[cause].parameters
    return HiddenEffect(cause, parameter.name, value)


def simulate(section: dict[str, Any], effect: HiddenEffect, afterload_fractions=None, duration_s: float | None = None):
    """Noise-free twitches of the truth's base law with ``effect``: (protocol, time_s, length_m, recorded force_n)."""
    specimen = section["specimen"]
    fiber = Fiber(specimen["length_mm"] * 1e-3, specimen["radius_mm"] * 1e-3, int(section["elements"]), float(section["density_kg_m3"]))
    law = law_from_config(section["law"], "data/truth/truth.yaml", "papillary.law")
    candidate = None
    values: dict[str, float] = {}
    if effect.cause is not None:
        candidate = fiber_candidates()[effect.cause]
        values = {effect.parameter: effect.value}
        law = candidate.extend_law(law, values)
    preloads = np.array([section["preloads_mn"][name] for name in ("high", "low")], dtype=float) * 1e-3
    duration = float(section["duration_s"] if duration_s is None else duration_s)
    step = float(section["simulation_time_step_s"])
    peak = simulate_twitches(law, fiber, Protocol(preloads, np.full(2, np.inf), duration, step)).force_n.max(axis=1)
    fractions = np.asarray(section["afterload_fractions"] if afterload_fractions is None else afterload_fractions, dtype=float)
    pre, after = [], []
    for preload, top in zip(preloads, peak):
        pre += [preload] * (1 + fractions.size)
        after += [np.inf] + list(np.round((preload + fractions * (top - preload)) * 1e4) / 1e4)
    protocol = Protocol(np.array(pre), np.array(after), duration, step)
    simulation = simulate_twitches(law, fiber, protocol)
    force = candidate.record_force(simulation.time_s, simulation.force_n, values) if candidate else simulation.force_n
    return protocol, simulation.time_s, simulation.length_m, force


def synthesize_case(section: dict[str, Any], folder: Path, seed: int, effect: HiddenEffect | None = None, afterload_fractions=None, duration_s: float | None = None) -> tuple[HiddenEffect, list[Path]]:
    """Write one seeded case into ``folder`` (``twitches.csv``, ``specimen.yaml``); returns the hidden effect and the files.

    ``section`` is the ``papillary`` section of data/truth/truth.yaml (base law, specimen, preloads,
    afterload fractions, sample rate, simulation step, noise); the shipped preload-dependent
    relaxation of that section is *not* applied: the only effect is the drawn one.
    """
    effect = draw(seed) if effect is None else effect
    protocol, time_s, length_m, force_n = simulate(section, effect, afterload_fractions, duration_s)
    every = int(round(1.0 / (float(section["sample_rate_hz"]) * protocol.time_step_s)))
    rng = np.random.default_rng(seed + 1000)
    noise = section["noise"]
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    csv_path, yaml_path = folder / "twitches.csv", folder / "specimen.yaml"
    sampled = time_s[::every]
    with atomic_path(csv_path) as tmp, open(tmp, "w", newline="") as handle:
        writer = csv.writer(handle, lineterminator="\n")
        writer.writerow(["preload_mn", "afterload_mn", "time_s", "length_mm", "force_mn"])
        for b in range(protocol.preload_n.size):
            length = length_m[b, ::every] * 1e3 + rng.normal(0.0, noise["length_sd_mm"], sampled.size)
            force = force_n[b, ::every] * 1e3 + rng.normal(0.0, noise["force_sd_mn"], sampled.size)
            after = protocol.afterload_n[b]
            after_text = "" if not np.isfinite(after) else f"{after * 1e3:.1f}"
            for t, l, f in zip(sampled, length, force):
                writer.writerow([f"{protocol.preload_n[b] * 1e3:.1f}", after_text, f"{t:.4f}", f"{l:.5f}", f"{f:.3f}"])
    with atomic_path(yaml_path) as tmp:
        tmp.write_text(
            f"# Papillary-muscle specimen (hidden-effect test case, seed {seed})\n"
            + yaml.safe_dump({key: float(value) for key, value in section["specimen"].items()}, sort_keys=False)
        )
    return effect, [csv_path, yaml_path]


def truth_base_law(section: dict[str, Any]):
    """The truth's base law (without any hidden effect), the calibration a perfect fit would give."""
    return law_from_config(section["law"], "data/truth/truth.yaml", "papillary.law")



def analyse_hidden_case(section: dict[str, Any], settings: FiberDiscrepancySettings, folder: Path, seed: int, signal: dict[str, Any] = TEST_SIGNAL):
    """Write the seeded case (:func:`draw`) into ``folder``, read it back with the project's reader and
    run the stage's analysis on it; returns the hidden effect and the :class:`FiberAnalysis`. The
    law handed to the stage is the truth's base law (the calibration of the parameters that are not
    refitted is taken as exact; the refitted ones start from it)."""
    effect, (csv_path, yaml_path) = synthesize_case(section, folder, seed, **signal)
    return effect, analyse_fiber(read_papillary(csv_path, yaml_path), truth_base_law(section), settings)


def check_hidden_case(seed: int, effect: HiddenEffect, result: FiberAnalysis) -> dict[str, Any]:
    """The checks of issue 9 on one case, each failure a line in ``failures``: the named cause is the
    hidden one ("none" when nothing is hidden, and then the sentence says "no significant
    discrepancy"); the recovered parameter is within 3 of its standard errors of the truth; the
    held-out gain and the lower end of its 95 % interval are positive; the sentence names the cause."""
    a = result.analysis
    row: dict[str, Any] = {"seed": seed, "hidden": effect.cause or "none", "named": a.cause or "none", "truth": effect.value, "sentence": result.sentence(), "failures": []}
    if a.cause != effect.cause or a.significant != (effect.cause is not None):
        row["failures"].append(f"named {a.cause} (significant {a.significant}), held-out gains {[(e['name'], e.get('heldout_gain_percent')) for e in a.ranking]}")
    if effect.cause is None:
        if "no significant discrepancy" not in row["sentence"]:
            row["failures"].append(f"sentence: {row['sentence']}")
        return row
    if a.extended is None:
        return row
    (parameter,) = a.extension_parameters()
    row.update(value=parameter["value"], se=parameter["standard_error"], gain=a.gain_percent, gain_ci95=list(a.gain_ci95))
    if a.cause == effect.cause and not abs(parameter["value"] - effect.value) < 3.0 * parameter["standard_error"]:
        row["failures"].append(f"{parameter['name']} = {parameter['value']:.5g} +- {parameter['standard_error']:.2g}, truth {effect.value:.5g}")
    if not (a.gain_percent > 0 and a.gain_ci95[0] > 0):
        row["failures"].append(f"gain {a.gain_percent:.3g} % (95 % CI {a.gain_ci95})")
    if effect.cause.replace("_", " ") not in row["sentence"]:
        row["failures"].append(f"sentence: {row['sentence']}")
    return row


def run_hidden_case(section: dict[str, Any], settings: FiberDiscrepancySettings, folder: Path, seed: int, signal: dict[str, Any] = TEST_SIGNAL) -> dict[str, Any]:
    """One seeded case through the stage with the checks of :func:`check_hidden_case`."""
    return check_hidden_case(seed, *analyse_hidden_case(section, settings, folder, seed, signal))


#: labels of the confusion matrix (:func:`cardiocal.discrepancy.confusion.confusion_matrix`)
LABELS: tuple[str, ...] = tuple(kind or "none" for kind in KINDS)
