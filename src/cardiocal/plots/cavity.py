"""Figure of the 0D ventricle, the analogue of Caruel 2013 Fig 4."""

from __future__ import annotations

from pathlib import Path

import h5py

from cardiocal.plots.common import plt, save_figure


def plot_cavity(path: str | Path, cavity_h5: str | Path, name: str) -> None:
    """V(t); Q(t) (inflow negative, outflow positive); Pv, Par, Pd, Pat against time; the PV loop."""
    with h5py.File(cavity_h5, "r") as handle:
        d = {k: handle[k][()] for k in handle if k != "meta"}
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
