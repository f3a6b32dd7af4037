"""Digital phantom of Lecarpentier's papillary-muscle twitches (Caruel 2013, Fig 2-3).

Truth: the 1D fibre model of :mod:`cardiocal.reduced.fiber1d` with the law under ``papillary.law``
of ``data/truth/truth.yaml``, *plus* what the paper reports its model misses (section 4, Fig 3(d)):
relaxation at the low preload comes later than at the high preload. In the truth the active state
lasts longer when the preload stretch is smaller:

    d(e_p) = d + delay_s_per_strain * max(e_ref - e_p, 0),

with e_p the preload strain of the twitch, so no single set of relaxation parameters (alpha_r, m0,
k_rs, d) of the baseline model fits both preloads. Each preload gets one isometric twitch and
afterloaded twitches at given fractions of its isometric peak force. The truth is integrated with
a fine step, sampled at the lab's rate, and Gaussian noise is added to length and force.
Written files: ``papillary/twitches.csv`` and ``papillary/specimen.yaml`` (format in
data/raw/README.md).
"""

from __future__ import annotations

import csv
import dataclasses
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from cardiocal.io import atomic_path
from cardiocal.muscle.config import law_from_config
from cardiocal.muscle.laws import TwitchActivation, TwitchContext
from cardiocal.reduced.fiber1d import Fiber, Protocol, simulate_twitches


@dataclass(frozen=True)
class PreloadDelayedActivation(TwitchActivation):
    """Truth activation: the active duration grows as the preload strain falls (see
    module docstring)."""

    reference_strain: float = 0.4
    delay_s_per_strain: float = 0.0

    def rates(self, time_s, context: TwitchContext, ec):
        delay = self.delay_s_per_strain * np.maximum(
            self.reference_strain - np.asarray(context.preload_strain), 0.0
        )
        base = TwitchActivation(
            self.k_atp_per_s,
            self.k_rs_per_s,
            self.onset_s,
            np.asarray(self.duration_s, dtype=float) + delay,
            self.ramp_s,
        )
        return base.rates(time_s, context, ec)


def truth_law(truth: dict[str, Any]):
    section = truth["papillary"]
    law = law_from_config(section["law"], "data/truth/truth.yaml", "papillary.law")
    extra = section["preload_dependent_relaxation"]
    activation = PreloadDelayedActivation(
        **{f.name: getattr(law.activation, f.name) for f in dataclasses.fields(TwitchActivation)},
        reference_strain=float(extra["reference_strain"]),
        delay_s_per_strain=float(extra["delay_s_per_strain"]),
    )
    return dataclasses.replace(law, activation=activation)


def simulate_truth(truth: dict[str, Any]) -> tuple[Protocol, Any, Fiber]:
    """Noise-free truth twitches on the fine grid: (protocol, simulation, fibre)."""
    section = truth["papillary"]
    specimen = section["specimen"]
    fiber = Fiber(
        specimen["length_mm"] * 1e-3,
        specimen["radius_mm"] * 1e-3,
        int(section["elements"]),
        float(section["density_kg_m3"]),
    )
    law = truth_law(truth)
    preloads = (
        np.array([section["preloads_mn"][name] for name in ("high", "low")], dtype=float) * 1e-3
    )
    duration, step = float(section["duration_s"]), float(section["simulation_time_step_s"])
    peak = simulate_twitches(
        law, fiber, Protocol(preloads, np.full(2, np.inf), duration, step)
    ).force_n.max(axis=1)
    fractions = np.asarray(section["afterload_fractions"], dtype=float)
    pre, after = [], []
    for preload, top in zip(preloads, peak, strict=True):
        pre += [preload] * (1 + fractions.size)
        after += [np.inf] + list(np.round((preload + fractions * (top - preload)) * 1e4) / 1e4)
    protocol = Protocol(np.array(pre), np.array(after), duration, step)
    return protocol, simulate_twitches(law, fiber, protocol), fiber


def synthesize(
    truth: dict[str, Any], raw_dir: Path, seed: int, truth_run_dir: Path | None = None
) -> list[Path]:
    section = truth["papillary"]
    protocol, simulation, _ = simulate_truth(truth)
    every = int(round(1.0 / (float(section["sample_rate_hz"]) * protocol.time_step_s)))
    time_s = simulation.time_s[::every]
    rng = np.random.default_rng(seed + 5)
    noise = section["noise"]
    folder = Path(raw_dir) / "papillary"
    folder.mkdir(parents=True, exist_ok=True)
    csv_path, yaml_path = folder / "twitches.csv", folder / "specimen.yaml"
    with atomic_path(csv_path) as tmp, open(tmp, "w", newline="") as handle:
        writer = csv.writer(handle, lineterminator="\n")
        writer.writerow(["preload_mn", "afterload_mn", "time_s", "length_mm", "force_mn"])
        for b in range(protocol.preload_n.size):
            length = simulation.length_m[b, ::every] * 1e3 + rng.normal(
                0.0, noise["length_sd_mm"], time_s.size
            )
            force = simulation.force_n[b, ::every] * 1e3 + rng.normal(
                0.0, noise["force_sd_mn"], time_s.size
            )
            after = protocol.afterload_n[b]
            after_text = "" if not np.isfinite(after) else f"{after * 1e3:.1f}"
            for t, length_mm, force_mn in zip(time_s, length, force, strict=True):
                writer.writerow(
                    [
                        f"{protocol.preload_n[b] * 1e3:.1f}",
                        after_text,
                        f"{t:.4f}",
                        f"{length_mm:.5f}",
                        f"{force_mn:.3f}",
                    ]
                )
    with atomic_path(yaml_path) as tmp:
        tmp.write_text(
            "# Papillary-muscle specimen (digital phantom; see data/raw/README.md)\n"
            + yaml.safe_dump(
                {key: float(value) for key, value in section["specimen"].items()}, sort_keys=False
            )
        )
    return [csv_path, yaml_path]
