"""Figure of the 0D ventricle, the analogue of Caruel 2013 Fig 4."""

from __future__ import annotations

from pathlib import Path

from cardiocal.plots.common import plt, save_figure
from cardiocal.reduced.cavity_store import CavityRecord


def plot_cavity(path: str | Path, record: CavityRecord, name: str) -> None:
    """V(t); Q(t) (inflow negative, outflow positive); Pv, Par, Pd, Pat against time; the PV loop
    of one parameter set's beat (a :class:`~cardiocal.reduced.cavity_store.CavityRecord`)."""
    d = record.traces
    t = d["time_s"]
    figure, axes = plt.subplots(2, 2, figsize=(10, 7))
    axes[0, 0].plot(t, d["volume_m3"] * 1e4, "k")
    axes[0, 0].set_ylabel(r"V ($10^{-4}$ m$^3$)")
    axes[0, 1].plot(t, d["outflow_m3_s"] * 1e4, "k")
    axes[0, 1].axhline(0.0, color="0.6", lw=0.8)
    axes[0, 1].set_ylabel(r"Q ($10^{-4}$ m$^3$/s)")
    for key, colour, label in (
        ("ventricular_pressure_pa", "k", "$P_v$"),
        ("arterial_pressure_pa", "tab:blue", "$P_{ar}$"),
        ("distal_pressure_pa", "tab:red", "$P_d$"),
        ("atrial_pressure_pa", "tab:green", "$P_{at}$"),
    ):
        axes[1, 0].plot(t, d[key] * 1e-4, color=colour, label=label)
    axes[1, 0].set_ylabel(r"pressure ($10^4$ Pa)")
    axes[1, 0].legend(fontsize=8)
    axes[1, 1].plot(d["volume_m3"] * 1e4, d["ventricular_pressure_pa"] * 1e-4, "k")
    axes[1, 1].set_xlabel(r"V ($10^{-4}$ m$^3$)")
    axes[1, 1].set_ylabel(r"$P_v$ ($10^4$ Pa)")
    for axis in axes.flat[:3]:
        axis.set_xlabel("time (s)")
    for axis in axes.flat:
        axis.grid(alpha=0.3)
    figure.suptitle(f"0D ventricle, parameter set '{name}'")
    save_figure(figure, path)


def plot_pv_calibration(path: str | Path, record) -> None:
    """The PV-loop calibration (a :class:`cardiocal.calibrate.pv_store.PVCalibrationRecord`): (a)
    the measured loop (volume less the fitted catheter offset) and the fitted model's; (b) pressure
    and (c) volume against the time since the beat's start, every recorded beat and the model; (d)
    the residuals in noise SDs against that time."""
    import numpy as np

    r, beat, summary = record.recording, record.beat, record.summary
    period = beat["time_s"][-1]
    first = summary["recording"]["first_beat_s"]
    tau = np.mod(r["time_s"] - first, period)
    volume = r["volume_m3"] - r["volume_offset_m3"]
    figure, axes = plt.subplots(2, 2, figsize=(10, 7))
    axes[0, 0].plot(volume * 1e6, r["pressure_pa"] / 1e3, ".", ms=1, color="0.6", label="measured")
    axes[0, 0].plot(
        beat["volume_m3"] * 1e6, beat["ventricular_pressure_pa"] / 1e3, "k", label="model"
    )
    axes[0, 0].set_xlabel("V (mL)")
    axes[0, 0].set_ylabel("$P_v$ (kPa)")
    axes[0, 0].legend(fontsize=8)
    axes[0, 1].plot(tau, r["pressure_pa"] / 1e3, ".", ms=1, color="0.6")
    axes[0, 1].plot(beat["time_s"], beat["ventricular_pressure_pa"] / 1e3, "k")
    axes[0, 1].set_ylabel("$P_v$ (kPa)")
    axes[1, 0].plot(tau, volume * 1e6, ".", ms=1, color="0.6")
    axes[1, 0].plot(beat["time_s"], beat["volume_m3"] * 1e6, "k")
    axes[1, 0].set_ylabel("V (mL)")
    noise = summary["noise_sd"]
    order = np.argsort(tau)
    for key, model, sd, colour, label in (
        ("pressure_pa", "model_pressure_pa", noise["pressure_pa"], "tab:red", "pressure"),
        ("volume_m3", "model_volume_m3", noise["volume_m3"], "tab:blue", "volume"),
    ):
        residual = (r[key] - r[model]) / sd
        kernel = np.ones(51) / 51.0
        axes[1, 1].plot(
            tau[order],
            np.convolve(residual[order], kernel, mode="same"),
            color=colour,
            label=f"{label} (running mean of 51)",
        )
    axes[1, 1].axhline(0.0, color="0.6", lw=0.8)
    axes[1, 1].set_ylabel("measured - model (noise SDs)")
    axes[1, 1].legend(fontsize=8)
    for axis in (axes[0, 1], axes[1, 0], axes[1, 1]):
        axis.set_xlabel("time since the beat's start (s)")
    for axis in axes.flat:
        axis.grid(alpha=0.3)
    figure.suptitle(
        "0D model calibrated on the PV loop: "
        f"reduced chi-square {summary['reduced_chi_square']:.2f}"
    )
    save_figure(figure, path)
