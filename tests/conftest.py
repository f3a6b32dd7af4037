"""Shared fixtures: the shipped truth model, and raw data synthesized into a temporary folder."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml

REPO = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="session")
def repo_root() -> Path:
    return REPO


@pytest.fixture(scope="session")
def truth() -> dict:
    """The shipped truth model (the answer key); tests may read it, the workflow never does."""
    return yaml.safe_load((REPO / "data" / "truth" / "truth.yaml").read_text())


@pytest.fixture(scope="session")
def config() -> dict:
    """The shipped workflow configuration."""
    return yaml.safe_load((REPO / "config" / "config.yaml").read_text())


@pytest.fixture(scope="session")
def motion_params(config) -> dict:
    """The ``motion`` config section, as the fit_apex_motion rule passes it."""
    return config["motion"]
