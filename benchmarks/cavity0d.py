"""Benchmark of the 0D ventricle: seconds of simulated time per second of wall (and CPU) time.

Run: ``env -u OPENBLAS_CORETYPE -u OPENBLAS_L2_SIZE .venv/bin/python benchmarks/cavity0d.py``.
Runs the ``paper`` set of config/config.yaml to its periodic steady state at the configured step and
at twice that step, on the compiled beat and on the law objects (the reference path); the target of
issue 6 is at least 100 x faster than real time on 2 cores (one core is used).

The first compiled run of a process loads the Numba machine code from its cache (or compiles it,
after a source change) and is reported on its own line; the compiled rows give the median and the
best of ``REPEATS`` runs after it. Wall times depend on what else the machine is running: compare
them with the CPU times.
"""

from __future__ import annotations

import copy
import statistics
import time
from pathlib import Path

import yaml

from cardiocal.muscle import law_from_config
from cardiocal.reduced.cavity0d import run_cavity

ROOT = Path(__file__).resolve().parents[1]
REPEATS = 7


def timed(section, law, law_objects):
    wall, cpu = time.perf_counter(), time.process_time()
    result = run_cavity(section, law, law_objects=law_objects)
    return result, time.perf_counter() - wall, time.process_time() - cpu


def main() -> None:
    config = yaml.safe_load((ROOT / "config" / "config.yaml").read_text())
    law = law_from_config(config["fiber"]["law"])
    section = copy.deepcopy(config["cavity0d"])
    result, wall, cpu = timed(section, law, False)
    simulated = result.cycles_to_steady_state * section["period_s"]
    print(f"first compiled run of the process (cache load or compilation): {wall:.3f} s wall / {cpu:.3f} s CPU for {simulated:.1f} s simulated")
    print(f"{'path':<12} {'dt ms':>6} {'beats':>6} {'sim s':>6} {'wall s':>15} {'CPU s':>15} {'x real time (wall)':>20} {'x real time (CPU)':>19}  EF")
    for factor in (1, 2):
        section = copy.deepcopy(config["cavity0d"])
        section["time_step_s"] *= factor
        for law_objects in (False, True):
            runs = [timed(section, law, law_objects) for _ in range(1 if law_objects else REPEATS)]
            result = runs[0][0]
            simulated = result.cycles_to_steady_state * section["period_s"]
            walls, cpus = [r[1] for r in runs], [r[2] for r in runs]
            wall, cpu = statistics.median(walls), statistics.median(cpus)
            label = "law objects" if law_objects else "compiled"
            spread = "" if law_objects else f" (best {simulated / min(walls):.0f} / {simulated / min(cpus):.0f})"
            print(
                f"{label:<12} {section['time_step_s'] * 1e3:>6g} {result.cycles_to_steady_state:>6d} {simulated:>6.1f} {wall:>15.4f} {cpu:>15.4f} "
                f"{simulated / wall:>20.1f} {simulated / cpu:>19.1f}  {result.metrics()['ejection_fraction']:.6f}{spread}"
            )
    print("target: >= 100 x real time (wall) on 2 cores; compiled rows: median of", REPEATS, "runs (best wall / CPU in brackets)")


if __name__ == "__main__":
    main()
