"""Summary figure of the phantom's Paramspace sweep (config/sweeps/phantom.tsv, rule sweep_phantom).

Each FE candidate of the discrepancy stage is run at the swept values; the figure shows what each
value does to the quantity the paper's model gets wrong: the peak extension |w| of every marker
(largest -w over the cycle, extension is w < 0), against the candidate's value, for every case.
The swept runs are points, the PCHIP surrogate the discrepancy fit interpolates between them is
the line, and the value the fit estimated (``results/discrepancy/phantom.json``) is marked.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from cardiocal.discrepancy.phantom import CANDIDATES, FE_CANDIDATES, CaseTrajectories
from cardiocal.phantom.compare import COMPONENT_INDEX
from cardiocal.plots.common import plt, save_figure
from cardiocal.units import unit_suffix


def peak_extension_mm(displacement_mm: np.ndarray) -> np.ndarray:
    """Largest extension -w over the time steps of (..., n_steps, n_markers, 3):
    (..., n_markers)."""
    return np.max(-displacement_mm[..., COMPONENT_INDEX["w"]], axis=-2)


def fitted_values(analysis: Mapping[str, Any]) -> dict[str, float]:
    """The fitted parameter value of every FE candidate the discrepancy stage fitted."""
    return {
        entry["name"]: entry["parameters"][0]["value"]
        for entry in analysis["ranking"]
        if entry["name"] in FE_CANDIDATES and entry.get("fitted") and entry.get("parameters")
    }


def plot_phantom_sweep(
    path: str | Path,
    trajectories: Mapping[str, CaseTrajectories],
    analysis: Mapping[str, Any],
) -> dict[str, Any]:
    """Draw the figure of every case's swept runs (:func:`cardiocal.discrepancy.phantom.read_sweep`)
    and the discrepancy result ``analysis``; return its numbers ({case: {candidate: {"values",
    "peak_extension_mm"}}})."""
    cases = sorted(trajectories)
    fitted = fitted_values(analysis)
    figure, axes = plt.subplots(
        len(cases),
        len(FE_CANDIDATES),
        figsize=(4.2 * len(FE_CANDIDATES), 3.0 * len(cases)),
        squeeze=False,
        sharey="row",
    )
    numbers: dict[str, Any] = {}
    for row, case in enumerate(cases):
        traj = trajectories[case]
        numbers[case] = {}
        for column, name in enumerate(FE_CANDIDATES):
            axis = axes[row, column]
            grid = traj.values[name]
            peaks = peak_extension_mm(traj.displacement_mm[name])
            fine = np.linspace(grid[0], grid[-1], 60) if len(grid) > 1 else grid
            curve = np.array([peak_extension_mm(traj.at(name, v)) for v in fine])
            for k, marker in enumerate(traj.marker_ids):
                line = axis.plot(fine, curve[:, k], lw=0.9)[0]
                axis.plot(
                    grid, peaks[:, k], "o", ms=4, color=line.get_color(), label=f"marker {marker}"
                )
            parameter = CANDIDATES[name].parameters[0]
            if name in fitted:
                cause = " (the cause)" if analysis.get("cause") == name else ""
                axis.axvline(fitted[name], color="k", ls="--", lw=0.8)
                axis.text(
                    fitted[name],
                    0.97,
                    f" fitted {fitted[name]:.3g}{unit_suffix(parameter.units)}{cause}",
                    transform=axis.get_xaxis_transform(),
                    fontsize=7,
                    va="top",
                )
            axis.set_xlabel(f"{parameter.name} ({parameter.units})")
            axis.set_title(f"case {case}: {name.replace('_', ' ')}", fontsize=9)
            axis.grid(alpha=0.3)
            numbers[case][name] = {"values": grid.tolist(), "peak_extension_mm": peaks.tolist()}
        axes[row, 0].set_ylabel("peak extension |w| (mm)")
    axes[0, -1].legend(fontsize=7)
    figure.tight_layout()
    save_figure(figure, path)
    return numbers
