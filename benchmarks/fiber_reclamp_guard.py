r"""The fibre stage's chi^2 about its fit, with and without the re-clamp guard.

Run::

    env -u OPENBLAS_CORETYPE -u OPENBLAS_L2_SIZE \
        .venv/bin/python benchmarks/fiber_reclamp_guard.py --seed 9101

One case of the fibre coverage study (``tests/discrepancy/hidden_fiber.py``: another muscle with a
linear preload-dependent delay, the short protocol) is calibrated as a user's run would be, and
the stage is run with ``preload_dependent_relaxation`` alone (as the study runs it) twice: with
every force sample weighted (``reclamp_guard_s`` 0) and with the config's guard. For each it prints
the fitted delay, its noise-only and witness standard errors, the truth's distance in noise-only
SEs, and the chi^2 along the delay alone (the other parameters at the fit) within +-3 SE: its
largest step between two of 61 neighbouring points and the twitch series that makes it.
``--noise-draws N`` then records the case's noise-free twitches again with N other noise
realisations, calibrates and fits each, and compares the spread of the delays with the standard
errors the fits state. Writes ``results/benchmarks/fiber_reclamp_guard_<seed>.json`` and a figure of
both slices beside it.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import sys
import tempfile
from pathlib import Path

import numpy as np
import yaml

ROOT = Path(__file__).resolve().parents[1]
CANDIDATE = "preload_dependent_relaxation"


def slice_chi2(
    problem, fitted, offsets_se: np.ndarray
) -> tuple[np.ndarray, list[dict[str, float]]]:
    """chi^2 (and each series' share) along the extension's parameter, the others at the fit."""
    from cardiocal.discrepancy.selection import _split

    k = fitted.values.size - 1
    rows = []
    for offset in offsets_se * fitted.standard_errors[k]:
        values = fitted.values.copy()
        values[k] += offset
        rows.append(_split(problem, values))
    per_series = [
        {name: float(np.sum((r / problem.noise_sd[name]) ** 2)) for name, r in series.items()}
        for series in problem.residuals_batch(rows, fitted.candidate, problem.conditions)
    ]
    return np.array([sum(row.values()) for row in per_series]), per_series


def stage_fit(data, law, stage, guard_s: float):
    """The stage's problem and its fit of the candidate, as the coverage study runs it
    (``analyse_fiber`` with the one candidate: its starts and settings), with the guard
    ``guard_s``."""
    from cardiocal.discrepancy.fiber import analyse_fiber

    analysis = analyse_fiber(
        data, law, dataclasses.replace(stage, candidates=(CANDIDATE,), reclamp_guard_s=guard_s)
    )
    fitted = analysis.analysis.extended
    if (
        fitted is None
    ):  # nothing named: the candidate's own fit from the ranking is not kept, so refit it
        from cardiocal.discrepancy.selection import fit

        fitted = fit(
            analysis.problem,
            analysis.problem.candidates[CANDIDATE],
            analysis.problem.conditions,
            stage.selection,
        )
    return analysis.problem, fitted


def noise_draws(case, config: dict, stage, guard_s: float, count: int, folder: Path) -> dict:
    """The delay fitted to ``count`` other noise realisations of the case (each calibrated as a
    user's run would be): their SD against the mean noise-only and witness standard errors."""
    from cardiocal.synth.papillary_effects import simulate_case, write_recording
    from tests.discrepancy import hidden_fiber

    recording = simulate_case(case)
    truth = case.truth()["equivalent"]["delay_per_strain_s"]
    values, noise_se, witness_se, covered = [], [], [], 0
    for k in range(count):
        csv_path, yaml_path = write_recording(
            folder / f"draw{k}",
            recording,
            case.specimen,
            case.noise,
            case.sample_rate_hz,
            np.random.default_rng([case.seed, 1000 + k]),
            f"seed {case.seed}, noise draw {k}",
        )
        data, calibrated = hidden_fiber.calibrated_data(csv_path, yaml_path, config)
        problem, fitted = stage_fit(data, calibrated.law, stage, guard_s)
        low, high = fitted.ci95()[-1]
        values.append(float(fitted.values[-1]))
        noise_se.append(float(fitted.standard_errors[-1]))
        witness_se.append(float(fitted.model_error_standard_errors[-1]))
        covered += bool(low <= truth <= high)
        print(
            (
                f"  draw {k}: delay {values[-1]:.5f}, noise-only SE {noise_se[-1]:.2g}, witness SE "
                f"{witness_se[-1]:.2g}"
            ),
            flush=True,
        )
    spread = float(np.std(values, ddof=1))
    return {
        "delays_s_per_strain": values,
        "spread_sd": spread,
        "mean_noise_only_se": float(np.mean(noise_se)),
        "mean_witness_se": float(np.mean(witness_se)),
        "mean_minus_truth": float(np.mean(values) - truth),
        "covered": covered,
        "draws": count,
    }


def main() -> None:
    sys.path.insert(0, str(ROOT))
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument(
        "--seed",
        type=int,
        default=9101,
        help=(
            "a fibre coverage seed (9101: with every sample weighted, its fit rests on a chi^2 "
            "jump)"
        ),
    )
    parser.add_argument(
        "--noise-draws",
        type=int,
        default=0,
        help="other noise realisations to refit, for the spread of the delay against its stated SE",
    )
    args = parser.parse_args()
    for variable in ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS"):
        os.environ[variable] = "1"
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from cardiocal.io import Meta, atomic_path, write_json
    from cardiocal.synth.papillary_effects import SHORT_SIGNAL, draw_case, write_case
    from tests.discrepancy import hidden_fiber

    truth_model = yaml.safe_load((ROOT / "data" / "truth" / "truth.yaml").read_text())
    config = yaml.safe_load((ROOT / "config" / "config.yaml").read_text())
    case = draw_case(args.seed, truth_model["papillary"], SHORT_SIGNAL, "linear_relaxation_delay")
    truth = case.truth()["equivalent"]["delay_per_strain_s"]
    csv_path, yaml_path = write_case(case, Path(tempfile.mkdtemp()))
    data, calibrated = hidden_fiber.calibrated_data(csv_path, yaml_path, config)
    stage = hidden_fiber.stage_settings(config)
    offsets_se = np.linspace(-3.0, 3.0, 61)
    out: dict[str, dict] = {}
    figure, axis = plt.subplots(figsize=(6.5, 4.0))
    for label, guard_s in (("every sample", 0.0), ("guard", stage.reclamp_guard_s)):
        problem, fitted = stage_fit(data, calibrated.law, stage, guard_s)
        chi2, per_series = slice_chi2(problem, fitted, offsets_se)
        steps = np.abs(np.diff(chi2))
        j = int(np.argmax(steps))
        jumping = max(
            per_series[j], key=lambda name: abs(per_series[j + 1][name] - per_series[j][name])
        )
        value, se, witness_se = (
            fitted.values[-1],
            fitted.standard_errors[-1],
            fitted.model_error_standard_errors[-1],
        )
        low, high = fitted.ci95()[-1]
        out[label] = {
            "reclamp_guard_s": guard_s,
            "delay_s_per_strain": float(value),
            "noise_only_se": float(se),
            "witness_se": float(witness_se),
            "ci95": [float(low), float(high)],
            "covers": bool(low <= truth <= high),
            "truth_offset_noise_se": float((truth - value) / se),
            "largest_step_chi2": float(steps[j]),
            "largest_step_at_se": [float(offsets_se[j]), float(offsets_se[j + 1])],
            "largest_step_series": jumping,
            "slice_offsets_se": offsets_se.tolist(),
            "slice_chi2": (chi2 - chi2[30]).tolist(),
            "fit": fitted.status(),
        }
        print(
            f"{label:12s} (guard {guard_s * 1e3:.0f} ms): delay {value:.5f} s per strain, "
            f"noise-only SE {se:.2g}, witness SE {witness_se:.2g}, 95 % [{low:.5f}, {high:.5f}] "
            f"{'covers' if low <= truth <= high else 'MISSES'} the truth {truth:.5f} "
            f"({(truth - value) / se:+.2f} SE); largest chi^2 step along the delay {steps[j]:.1f} "
            f"between {offsets_se[j]:+.1f} and {offsets_se[j + 1]:+.1f} SE ({jumping})"
        )
        axis.plot(
            offsets_se, chi2 - chi2[30], marker=".", label=f"{label} (noise-only SE {se:.2g})"
        )
        if args.noise_draws:
            draws = noise_draws(
                case, config, stage, guard_s, args.noise_draws, Path(tempfile.mkdtemp())
            )
            out[label]["noise_draws"] = draws
            print(
                f"  {draws['draws']} other noise draws: delays spread by {draws['spread_sd']:.2g} "
                f"(SD) against a mean noise-only SE {draws['mean_noise_only_se']:.2g} and witness "
                f"SE {draws['mean_witness_se']:.2g}; mean - truth "
                f"{draws['mean_minus_truth']:+.2g}; covered {draws['covered']}/{draws['draws']}"
            )
    axis.set(
        xlabel="delay - fitted delay (noise-only SEs of each fit)",
        ylabel="chi^2 - chi^2 at the fit",
        yscale="symlog",
        title=f"fibre coverage seed {args.seed}: chi^2 along the delay, others at the fit",
    )
    axis.legend()
    output = ROOT / "results" / "benchmarks" / f"fiber_reclamp_guard_{args.seed}.json"
    output.parent.mkdir(parents=True, exist_ok=True)
    figure.tight_layout()
    with atomic_path(output.with_suffix(".png")) as tmp:
        figure.savefig(tmp, format="png", dpi=120)
    write_json(
        output,
        {"seed": args.seed, "truth_delay_s_per_strain": truth, **out},
        Meta(params={"seed": args.seed, "candidate": CANDIDATE, "noise_draws": args.noise_draws}),
    )
    print(f"wrote {output} and {output.with_suffix('.png').name}")


if __name__ == "__main__":
    main()
