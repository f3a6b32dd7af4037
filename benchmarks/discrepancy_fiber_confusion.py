"""Confusion matrix of the fibre discrepancy stage over seeded hidden-effect cases (issue 9).

Each seed draws a hidden effect (or none) with :func:`cardiocal.synth.papillary_effects.draw`,
writes the twitches in the documented formats (short signals of the tests: two preloads, an
isometric and three afterloaded twitches each, 0.4 s), runs the analysis with the shipped
``discrepancy_fiber`` settings and prints one line per case and the matrix hidden x named.

    .venv/bin/python benchmarks/discrepancy_fiber_confusion.py --seeds 2-21
"""

from __future__ import annotations

import argparse
import dataclasses
import tempfile
import time
from pathlib import Path

import numpy as np
import yaml

from cardiocal.calibrate.papillary_data import read_papillary
from cardiocal.discrepancy.fiber import FiberDiscrepancySettings, analyse_fiber
from cardiocal.synth.papillary_effects import KINDS, synthesize_case, truth_base_law

REPO = Path(__file__).resolve().parents[1]
SMALL = {"afterload_fractions": (0.2, 0.5, 0.8), "duration_s": 0.4}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", default="2-21", help="first-last seed (inclusive)")
    args = parser.parse_args()
    first, last = (int(s) for s in args.seeds.split("-"))
    section = yaml.safe_load((REPO / "data" / "truth" / "truth.yaml").read_text())["papillary"]
    config = yaml.safe_load((REPO / "config" / "config.yaml").read_text())["discrepancy_fiber"]
    settings = FiberDiscrepancySettings.from_config(config)
    settings = dataclasses.replace(settings, selection=dataclasses.replace(settings.selection, bootstrap_samples=500))
    names = [k or "none" for k in KINDS]
    matrix = np.zeros((len(names), len(names)), dtype=int)
    passed = 0
    for seed in range(first, last + 1):
        start = time.perf_counter()
        with tempfile.TemporaryDirectory() as folder:
            effect, (csv_path, yaml_path) = synthesize_case(section, Path(folder), seed, **SMALL)
            result = analyse_fiber(read_papillary(csv_path, yaml_path), truth_base_law(section), settings)
        a = result.analysis
        hidden, named = effect.cause or "none", a.cause or "none"
        matrix[names.index(hidden), names.index(named)] += 1
        line = f"seed {seed:3d}  hidden {hidden:29s} named {named:29s}"
        ok = named == hidden
        if a.extended is not None:
            (p,) = a.extension_parameters()
            within = abs(p["value"] - effect.value) < 3 * p["standard_error"] if effect.cause == a.cause else False
            ok = ok and within and a.gain_ci95[0] > 0
            line += f" {p['name']} = {p['value']:.4g} +- {p['standard_error']:.2g} (truth {effect.value:.4g}, |d|/se {abs(p['value'] - effect.value) / p['standard_error']:.2f})"
            line += f" gain {a.gain_percent:.0f} % [{a.gain_ci95[0]:.0f}, {a.gain_ci95[1]:.0f}]"
        else:
            line += f" reduced chi2 {a.diagnostics_before.reduced_chi2:.3f}"
        passed += ok
        print(f"{line}  {'PASS' if ok else 'FAIL'}  ({time.perf_counter() - start:.0f} s)", flush=True)
    width = max(len(n) for n in names)
    print("\nhidden \\ named".ljust(width + 2) + " ".join(f"{n[:12]:>12s}" for n in names))
    for name, row in zip(names, matrix):
        print(name.ljust(width + 2) + " ".join(f"{v:12d}" for v in row))
    print(f"\n{passed}/{last - first + 1} cases pass every check (cause, parameter within 3 SE, gain CI > 0)")


if __name__ == "__main__":
    main()
