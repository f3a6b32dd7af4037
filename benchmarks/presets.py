"""The workflow's config as a run on a preset sees it: ``config/config.yaml`` with an overlay of
``config/presets/`` merged over it by Snakemake's own merge (key by key, the overlay last)."""

from __future__ import annotations

from pathlib import Path

import yaml
from snakemake.utils import update_config

ROOT = Path(__file__).resolve().parents[1]


def preset_config(overlay: Path) -> dict:
    """The main config with ``overlay`` merged over it."""
    config = yaml.safe_load((ROOT / "config" / "config.yaml").read_text())
    update_config(config, yaml.safe_load(overlay.read_text()))
    return config
