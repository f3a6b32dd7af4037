"""BSDIR speed: time per registered frame and per series of the shipped tagged series (Zhu 2014
section 5.2), with the workflow's settings (``config/config.yaml``, ``strain.bsdir``).

Prints, per case: frames registered, wall-clock seconds per series and per frame, process CPU
seconds (ITK threads included) and CPU / wall (below the thread count when the cores were busy).

    .venv/bin/python benchmarks/bsdir_speed.py              # cases A and B
    .venv/bin/python benchmarks/bsdir_speed.py --cases A
"""

from __future__ import annotations

import argparse
import os
import time
from pathlib import Path

import yaml

from cardiocal.imaging.registration import BsdirSettings, register_series
from cardiocal.imaging.tagged_io import read_tagged_series


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--cases", nargs="+", default=["A", "B"])
    args = parser.parse_args()
    config = yaml.safe_load(Path("config/config.yaml").read_text())
    settings = BsdirSettings(**{key: tuple(value) if isinstance(value, list) else value for key, value in config["strain"]["bsdir"].items()})
    print(f"settings: {settings}")
    print(f"{'case':>4} {'frames':>6} {'pixels':>9} | {'s/series':>8} {'s/frame':>7} {'CPU s':>7} | {'CPU/wall':>8}")
    for case in args.cases:
        series = read_tagged_series(Path(config["data_dir"]) / config["cases"][case]["tagged"])
        wall, cpu = time.perf_counter(), time.process_time()
        register_series(series.frames, series.grid, settings)
        wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
        registered = series.frames.shape[0] - 1
        rows, cols = series.grid.shape
        print(f"{case:>4} {registered:6d} {f'{rows}x{cols}':>9} | {wall:8.1f} {wall / registered:7.2f} {cpu:7.1f} | {cpu / wall:8.2f}")


if __name__ == "__main__":
    main()
