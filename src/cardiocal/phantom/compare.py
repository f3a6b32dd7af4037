"""FE against the measured markers (Zhu 2014, Fig 5): RMSE, largest error, and the signed error of w
at its extreme (the paper's "maximum displacement w is slightly under-estimated")."""

from __future__ import annotations

import numpy as np

from cardiocal.phantom.markers import MeasuredComponent, model_at_frames, offset_free_residual
from cardiocal.phantom.simulate import PhantomRun

COMPONENT_INDEX = {"u": 0, "v": 1, "w": 2}


def simulated_at_frames(run: PhantomRun, measured: MeasuredComponent) -> np.ndarray:
    index = run.marker_ids.index(measured.marker)
    return model_at_frames(
        run.time_s,
        run.marker_displacement_mm[:, index, COMPONENT_INDEX[measured.component]],
        measured.time_s,
    )


def peak_window(model_mm: np.ndarray, fraction: float = 0.9) -> np.ndarray:
    """Frames where |model| is within ``fraction`` of its extreme (the w peak of Fig 5)."""
    return np.abs(model_mm) >= fraction * np.abs(model_mm).max()


def marker_metrics(run: PhantomRun, measured: list[MeasuredComponent]) -> dict:
    """Per marker and component: ``rmse_mm`` and ``max_error_mm`` of the offset-free residual.
    Per marker: ``w_peak_error_mm``, the signed mean of (model - measured) w over the peak window,
    and ``w_peak_underestimate_mm``, the same with the sign of the peak removed: positive when the
    model's |w| at the peak is smaller than measured (the paper's finding)."""
    rmse: dict[str, dict[str, float]]
    largest: dict[str, dict[str, float]]
    rmse, largest, peak_error, underestimate = {}, {}, {}, {}
    for m in measured:
        model = simulated_at_frames(run, m)
        residual = offset_free_residual(model, m.position_mm)
        key = f"marker{m.marker}"
        rmse.setdefault(key, {})[m.component] = float(np.sqrt(np.mean(residual**2)))
        largest.setdefault(key, {})[m.component] = float(np.max(np.abs(residual)))
        if m.component == "w":
            window = peak_window(model)
            peak_error[key] = float(residual[window].mean())
            underestimate[key] = float(-np.sign(model[window].mean()) * residual[window].mean())
    return {
        "rmse_mm": rmse,
        "max_error_mm": largest,
        "w_peak_error_mm": peak_error,
        "w_peak_underestimate_mm": underestimate,
    }
