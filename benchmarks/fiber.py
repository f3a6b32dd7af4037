"""Benchmark of the 1D fibre: one twitch at N = 1 and N = 20 elements, a batch of 156 twitches on
the compiled path and on the law objects, and the whole calibration.

Run: ``env -u OPENBLAS_CORETYPE -u OPENBLAS_L2_SIZE .venv/bin/python benchmarks/fiber.py``.
Prints wall and CPU seconds (best of ``--repeat``; the compiled path compiled beforehand), the
compiled path's speed-up over the law objects, and the targets: a twitch under 0.2 s, the
calibration under 60 s on 2 cores; writes ``results/benchmarks/fiber.json``.
"""

from __future__ import annotations

import argparse
import functools
import time
from pathlib import Path

import numpy as np
import yaml

from cardiocal.calibrate.fiber import CalibrationSettings, calibrate
from cardiocal.calibrate.papillary_data import read_papillary
from cardiocal.muscle import law_from_config
from cardiocal.reduced import Fiber, Protocol, simulate_twitches

ROOT = Path(__file__).resolve().parents[1]


def timed(function, repeat: int) -> tuple[float, float]:
    best_wall, best_cpu = np.inf, np.inf
    for _ in range(repeat):
        wall, cpu = time.perf_counter(), time.process_time()
        function()
        best_wall, best_cpu = (
            min(best_wall, time.perf_counter() - wall),
            min(best_cpu, time.process_time() - cpu),
        )
    return best_wall, best_cpu


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--skip-calibration", action="store_true")
    parser.add_argument(
        "--output", type=Path, default=ROOT / "results" / "benchmarks" / "fiber.json"
    )
    args = parser.parse_args()
    from cardiocal.io import Meta, write_json

    figures: dict[str, dict[str, float]] = {}
    config = yaml.safe_load((ROOT / "config" / "config.yaml").read_text())
    fiber_config = config["fiber"]
    law = law_from_config(fiber_config["law"])
    protocol = Protocol(np.array([0.01]), np.array([0.06]), 0.5, fiber_config["time_step_s"])
    print(f"one afterloaded twitch, 0.5 s at dt = {fiber_config['time_step_s']} s (BDF2):")
    for elements in (1, 20):
        fiber = Fiber(5e-3, 1.3e-3, elements, fiber_config["density_kg_m3"])
        simulate_twitches(
            law, fiber, protocol
        )  # compile (cached after the first run in a checkout)
        wall, cpu = timed(functools.partial(simulate_twitches, law, fiber, protocol), args.repeat)
        target = "   (target < 0.2 s)" if elements == 1 else ""
        print(f"  N = {elements:2d}: {wall:.3f} s wall, {cpu:.3f} s CPU{target}")
        figures[f"one_twitch_N{elements}"] = {"wall_s": wall, "cpu_s": cpu}
    batch = Protocol(
        np.full(156, 0.01), np.linspace(0.03, 0.2, 156), 0.5, fiber_config["time_step_s"]
    )
    one_element = Fiber(5e-3, 1.3e-3, 1, 1000.0)
    for path, law_objects in (("compiled", False), ("law_objects", True)):
        wall, cpu = timed(
            functools.partial(simulate_twitches, law, one_element, batch, law_objects=law_objects),
            1,
        )
        print(
            "  batch of 156 twitches at N = 1 (one Jacobian of the joint fit), "
            f"{path.replace('_', ' ')}: {wall:.3f} s wall, {cpu:.3f} s CPU"
        )
        figures[f"batch_156_{path}"] = {"wall_s": wall, "cpu_s": cpu}
    ratio = figures["batch_156_law_objects"]["wall_s"] / figures["batch_156_compiled"]["wall_s"]
    print(f"  compiled path: {ratio:.0f} x faster than the law objects")
    figures["compiled_speedup"] = {"ratio": ratio}
    if not args.skip_calibration:
        raw = Path(config["data_dir"])
        data = read_papillary(
            ROOT / raw / config["papillary"]["twitches"],
            ROOT / raw / config["papillary"]["specimen"],
        )
        settings = CalibrationSettings.from_config(fiber_config)
        wall, cpu = timed(lambda: calibrate(data, law, settings), 1)
        print(
            f"whole calibration ({len(data.twitches)} twitches, {len(settings.joint)} joint "
            f"parameters): {wall:.1f} s wall, {cpu:.1f} s CPU   (target < 60 s)"
        )
        figures["calibration"] = {"wall_s": wall, "cpu_s": cpu}
    write_json(
        args.output,
        figures,
        Meta(params={"repeat": args.repeat, "time_step_s": fiber_config["time_step_s"]}),
    )


if __name__ == "__main__":
    main()
