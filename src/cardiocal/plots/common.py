"""Shared figure helpers: a non-interactive backend and atomic PNG saving."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from cardiocal.io import atomic_path  # noqa: E402


def save_figure(figure: plt.Figure, path: str | Path, dpi: int = 130) -> None:
    """Save ``figure`` as PNG atomically and close it."""
    with atomic_path(path) as tmp:
        figure.savefig(tmp, dpi=dpi, format="png", bbox_inches="tight")
    plt.close(figure)
