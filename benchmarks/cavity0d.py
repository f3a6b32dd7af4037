"""Benchmark of the 0D ventricle: simulated seconds per second of wall and CPU time, against an
independent code, and a Latin-hypercube sweep for Newton failures.

Run: ``env -u OPENBLAS_CORETYPE -u OPENBLAS_L2_SIZE .venv/bin/python benchmarks/cavity0d.py``
(``--sweep 1000`` parameter sets by default; ``--output`` the JSON, default
``results/benchmarks/cavity0d.json``). One core is used throughout (BLAS limited to one thread).

1. The ``paper`` set of config/config.yaml to its periodic steady state, at the configured step and
   at twice it, on the compiled beat (median and best of ``REPEATS`` runs, after a first run that
   loads or compiles the Numba machine code, reported on its own line) and on the law objects.
   Target: the compiled beat at least 1000 x real time on one core.
2. The same loop by the independent event-driven code (:mod:`cardiocal.synth.cavity_truth`: scipy's
   Radau with exact valve events, relative tolerance 1e-6, sampled at 1 ms): its time, the ratio of
   the two, and how far their EDV, ESV and peak pressure differ.
3. A Latin hypercube (scipy.stats.qmc, seed 2021) of ``--sweep`` parameter sets over the ranges of
   :data:`SWEEP_RANGES` (sigma0, the passive scale, the four Windkessel parameters, the atrial
   pressure's level, the heart period), each run to its periodic steady state by the compiled beat
   through :func:`cardiocal.calibrate.cavity.model_beat`; every failure is listed with its
   parameters (target: no Newton failure; a set whose beats have not reached their periodic state
   within ``cavity0d.max_cycles``, a slow Windkessel against a short period, is counted apart).
Wall times also count the time other processes take from the core; the CPU times do not.
"""

from __future__ import annotations

import argparse
import copy
import functools
import statistics
import time
from pathlib import Path

import numpy as np
import yaml
from scipy.stats import qmc
from threadpoolctl import threadpool_info, threadpool_limits

from cardiocal.calibrate.cavity import initial_values, model_beat
from cardiocal.errors import ConvergenceError
from cardiocal.muscle import law_from_config
from cardiocal.reduced.cavity0d import run_cavity
from cardiocal.synth.cavity_truth import event_cavity_from_config, simulate_event_loop

ROOT = Path(__file__).resolve().parents[1]
REPEATS = 21
#: (low, high) of each swept parameter, log-uniform for the positive scales (the names of
#: cardiocal.calibrate.cavity.PARAMETERS, and period_s)
SWEEP_RANGES = {
    "sigma0_pa": (5e4, 3e5),
    "passive_scale": (0.5, 2.0),
    "circulation.Rp_pa_s_m3": (5e6, 2e7),
    "circulation.Cp_m3_per_pa": (1e-9, 5e-9),
    "circulation.Rd_pa_s_m3": (4e7, 1.6e8),
    "circulation.Cd_m3_per_pa": (9e-9, 3.6e-8),
    "atrial_pressure_scale": (0.5, 2.0),
    "period_s": (0.5, 1.2),
}


def timed(function):
    wall, cpu = time.perf_counter(), time.process_time()
    result = function()
    return result, time.perf_counter() - wall, time.process_time() - cpu


def speed(config, law) -> dict:
    figures = {}
    section = copy.deepcopy(config["cavity0d"])
    result, wall, cpu = timed(lambda: run_cavity(section, law))
    simulated = result.cycles_to_steady_state * section["period_s"]
    print(
        f"first compiled run of the process (cache load or compilation): {wall:.3f} s wall / "
        f"{cpu:.3f} s CPU for {simulated:.1f} s simulated"
    )
    figures["first_run"] = {"wall_s": wall, "cpu_s": cpu}
    print(
        f"{'path':<12} {'dt ms':>6} {'beats':>6} {'sim s':>6} {'wall s':>10} {'CPU s':>10} "
        f"{'x real time (wall)':>19} {'x real time (CPU)':>18}  EF"
    )
    for factor in (1, 2):
        section = copy.deepcopy(config["cavity0d"])
        section["time_step_s"] *= factor
        for law_objects in (False, True):
            runs = [
                timed(functools.partial(run_cavity, section, law, law_objects=law_objects))
                for _ in range(1 if law_objects else REPEATS)
            ]
            result = runs[0][0]
            simulated = result.cycles_to_steady_state * section["period_s"]
            wall, cpu = statistics.median(r[1] for r in runs), statistics.median(r[2] for r in runs)
            label = "law objects" if law_objects else "compiled"
            print(
                f"{label:<12} {section['time_step_s'] * 1e3:>6g} "
                f"{result.cycles_to_steady_state:>6d} {simulated:>6.1f} {wall:>10.4f} {cpu:>10.4f} "
                f"{simulated / wall:>19.1f} {simulated / cpu:>18.1f}  "
                f"{result.metrics()['ejection_fraction']:.6f}"
            )
            figures[f"{label.replace(' ', '_')}_dt{section['time_step_s'] * 1e3:g}ms"] = {
                "beats": result.cycles_to_steady_state, "wall_s": wall, "cpu_s": cpu,
                "x_real_time_wall": simulated / wall, "x_real_time_cpu": simulated / cpu,
                "best_x_real_time_cpu": simulated / min(r[2] for r in runs),
            }  # fmt: skip
    return figures


def against_the_independent_code(config, law) -> dict:
    section = copy.deepcopy(config["cavity0d"])
    model = event_cavity_from_config(section, law)
    event, event_wall, event_cpu = timed(
        lambda: simulate_event_loop(
            model, float(section["initial_arterial_pressure_pa"]), 1e-3, rtol=1e-6
        )
    )
    runs = [timed(lambda: run_cavity(section, law)) for _ in range(REPEATS)]
    ours, wall, cpu = (
        runs[0][0],
        statistics.median(r[1] for r in runs),
        statistics.median(r[2] for r in runs),
    )
    differences = {
        key: ours.metrics()[key] / event.metrics()[key] - 1.0
        for key in ("edv_m3", "esv_m3", "peak_pressure_pa")
    }
    print(
        f"independent code (scipy Radau, events, rtol 1e-6): {event.cycles_to_steady_state} beats "
        f"in {event_wall:.1f} s wall / {event_cpu:.1f} s CPU ({event.rhs_evaluations} right-hand "
        f"sides); the compiled BDF2 beat ({section['time_step_s'] * 1e3:g} ms) is "
        f"{event_cpu / cpu:.0f} x faster in CPU time"
    )
    print(
        "  relative difference, compiled - independent: "
        + ", ".join(f"{k} {v:+.2e}" for k, v in differences.items())
    )
    return {
        "independent": {
            "beats": event.cycles_to_steady_state,
            "wall_s": event_wall,
            "cpu_s": event_cpu,
            "rhs_evaluations": event.rhs_evaluations,
        },
        "compiled": {"beats": ours.cycles_to_steady_state, "wall_s": wall, "cpu_s": cpu},
        "cpu_ratio": event_cpu / cpu,
        "relative_difference": differences,
    }


def sweep(config, law, count: int) -> dict:
    section = copy.deepcopy(config["cavity0d"])
    names = list(SWEEP_RANGES)
    low, high = (np.log([SWEEP_RANGES[n][k] for n in names]) for k in (0, 1))
    points = np.exp(qmc.scale(qmc.LatinHypercube(d=len(names), seed=2021).random(count), low, high))
    failures, cycles = [], []
    start = time.process_time()
    for row in points:
        drawn = dict(zip(names, map(float, row), strict=True))
        values = {
            **initial_values(section, None),
            **{k: v for k, v in drawn.items() if k != "period_s"},
        }
        try:
            cycles.append(
                model_beat(section, law, drawn["period_s"], values).cycles_to_steady_state
            )
        except ConvergenceError as error:
            failures.append({"parameters": drawn, "error": str(error)})
    cpu = time.process_time() - start
    newton = [f for f in failures if "Newton did not converge" in f["error"]]
    print(
        f"Latin hypercube of {count} parameter sets ({', '.join(names)}): {len(newton)} Newton "
        f"failures (target: none), {len(failures) - len(newton)} not periodic within "
        f"cavity0d.max_cycles, {cpu:.1f} s CPU, beats to steady state "
        f"{min(cycles, default=0)}-{max(cycles, default=0)}"
    )
    for failure in failures:
        print(
            "  failed:", failure["error"], {k: f"{v:.4g}" for k, v in failure["parameters"].items()}
        )
    return {
        "count": count, "ranges": SWEEP_RANGES, "newton_failures": len(newton),
        "not_periodic": len(failures) - len(newton), "failures": failures,
        "cpu_s": cpu, "beats_to_steady_state": [min(cycles, default=0), max(cycles, default=0)],
    }  # fmt: skip


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument(
        "--sweep", type=int, default=1000, help="Latin-hypercube parameter sets (0: none)"
    )
    parser.add_argument(
        "--output", type=Path, default=ROOT / "results" / "benchmarks" / "cavity0d.json"
    )
    args = parser.parse_args()
    from cardiocal.io import Meta, write_json

    kernels = sorted(
        {f"{i.get('internal_api')} {i.get('architecture')}" for i in threadpool_info()}
    )
    print("BLAS kernels:", ", ".join(kernels))
    config = yaml.safe_load((ROOT / "config" / "config.yaml").read_text())
    law = law_from_config(config["fiber"]["law"])
    with threadpool_limits(limits=1):
        figures = {
            "speed": speed(config, law),
            "independent_code": against_the_independent_code(config, law),
        }
        if args.sweep:
            figures["sweep"] = sweep(config, law, args.sweep)
    best = figures["speed"]["compiled_dt2ms"]["x_real_time_cpu"]
    print(f"compiled beat at 2 ms: {best:.0f} x real time in CPU time on one core (target >= 1000)")
    write_json(
        args.output, figures, Meta(params={"repeat": REPEATS, "sweep": args.sweep, "blas": kernels})
    )


if __name__ == "__main__":
    main()
