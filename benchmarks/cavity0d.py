"""Benchmark of the 0D ventricle: seconds of simulated time per second of wall (and CPU) time.

Run: ``env -u OPENBLAS_CORETYPE -u OPENBLAS_L2_SIZE .venv/bin/python benchmarks/cavity0d.py``.
Runs the ``paper`` set of config/config.yaml to its periodic steady state at the configured step and
at twice that step; the target of issue 6 is at least 100 x faster than real time on 2 cores.
"""

from __future__ import annotations

import copy
import time
from pathlib import Path

import yaml

from cardiocal.muscle import law_from_config
from cardiocal.reduced.cavity0d import run_cavity

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    config = yaml.safe_load((ROOT / "config" / "config.yaml").read_text())
    law = law_from_config(config["fiber"]["law"])
    for factor in (1, 2):
        section = copy.deepcopy(config["cavity0d"])
        section["time_step_s"] *= factor
        wall, cpu = time.perf_counter(), time.process_time()
        result = run_cavity(section, law)
        wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
        simulated = result.cycles_to_steady_state * section["period_s"]
        print(
            f"dt = {section['time_step_s'] * 1e3:g} ms: {result.cycles_to_steady_state} beats ({simulated:.1f} s simulated) "
            f"in {wall:.2f} s wall / {cpu:.2f} s CPU -> {simulated / wall:.2f} x real time (wall), {simulated / cpu:.2f} x (CPU); "
            f"EF {result.metrics()['ejection_fraction']:.4f}   (target >= 100 x)"
        )


if __name__ == "__main__":
    main()
