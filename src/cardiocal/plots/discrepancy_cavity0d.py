"""Figure of the 0D discrepancy stage: residuals over the cardiac cycle before and after the
extension, and the ranking."""

from __future__ import annotations

import textwrap
from pathlib import Path

import numpy as np

from cardiocal.discrepancy.cavity0d import ML_PER_M3, CavityAnalysis
from cardiocal.plots.common import plt, save_figure
from cardiocal.plots.ranking import plot_ranking

#: samples of the running mean that shows the residuals' structure through the noise
RUNNING_MEAN_SAMPLES = 25


def _running_mean(values: np.ndarray) -> np.ndarray:
    return np.convolve(values, np.ones(RUNNING_MEAN_SAMPLES) / RUNNING_MEAN_SAMPLES, mode="same")


def plot_discrepancy_cavity0d(path: str | Path, result: CavityAnalysis) -> None:
    """Pressure (top left) and volume (bottom left) residuals model - data against the time since
    the beat's start, every beat pooled and shown as a running mean: baseline dotted, extended
    solid (only the baseline when nothing is named); the windows of the cycle (the witnesses) as
    vertical lines, the grey band +-2 noise SDs of one sample. Right: the measured PV loop and the
    two models' loops. Bottom: held-out RMSE (noise SDs) of the baseline and of every fitted
    candidate. The quotable sentence is the title."""
    problem, analysis = result.problem, result.analysis
    recording = problem.recording
    tau = recording.beat_time_s()
    order = np.argsort(tau, kind="stable")
    figure = plt.figure(figsize=(11, 10))
    grid = figure.add_gridspec(3, 2, height_ratios=[1.0, 1.0, 0.7])
    axes = {"pressure": figure.add_subplot(grid[0, 0]), "volume": figure.add_subplot(grid[1, 0])}
    loop_axis = figure.add_subplot(grid[:2, 1])
    fits = [("baseline", analysis.baseline, None, ":", "0.2")] + (
        [(analysis.cause, analysis.extended, analysis.cause, "-", "tab:green")]
        if analysis.extended
        else []
    )
    offset_free = None
    for label, fit, candidate_name, style, colour in fits:
        base, extension = (
            fit.values[: len(problem.base_parameters)],
            fit.values[len(problem.base_parameters) :],
        )
        candidate = problem.candidates[candidate_name] if candidate_name else None
        pressure, volume, beat = problem.prediction(base, candidate, extension)
        residual = {
            "pressure": pressure - recording.pressure_pa,
            "volume": ML_PER_M3 * (volume - recording.volume_m3),
        }
        for kind, axis in axes.items():
            axis.plot(
                tau[order],
                _running_mean(residual[kind][order]),
                style,
                color=colour,
                lw=1.2,
                label=label,
            )
        values = problem.values_of(base)
        offset = (
            values["parallel_conductance_m3"] + values["volume_drift_m3_per_s"] * recording.time_s
        )
        if offset_free is None:
            offset_free = recording.volume_m3 - offset
        loop_axis.plot(
            ML_PER_M3 * beat.volume_m3,
            beat.ventricular_pressure_pa / 1e3,
            style,
            color=colour,
            lw=1.4,
            label=label,
        )
    assert offset_free is not None
    loop_axis.plot(
        ML_PER_M3 * offset_free,
        recording.pressure_pa / 1e3,
        ".",
        ms=1,
        color="0.6",
        zorder=0,
        label="measured (baseline's offset removed)",
    )
    loop_axis.set_xlabel("V (mL)")
    loop_axis.set_ylabel("$P_v$ (kPa)")
    loop_axis.legend(fontsize=8)
    for kind, axis, sd, unit in (
        ("pressure", axes["pressure"], problem.pressure_noise_sd_pa, "Pa"),
        ("volume", axes["volume"], problem.volume_noise_sd_ml, "mL"),
    ):
        axis.axhspan(-2 * sd, 2 * sd, color="0.85", zorder=0)
        for edge in problem.window_edges_s[1:-1]:
            axis.axvline(edge, color="0.75", lw=0.6)
        axis.axhline(0.0, color="0.5", lw=0.6)
        axis.set_ylabel(f"{kind} residual ({unit}), running mean of {RUNNING_MEAN_SAMPLES}")
        axis.set_xlabel("time since the beat's start (s)")
        axis.grid(alpha=0.3)
    axes["pressure"].legend(fontsize=8)
    plot_ranking(figure.add_subplot(grid[2, :]), analysis)
    figure.suptitle("\n".join(textwrap.wrap(result.sentence(), 130)), fontsize=8)
    figure.tight_layout()
    save_figure(figure, path)
