"""Shared fixtures: the shipped truth model, and raw data synthesized into a temporary folder."""

from __future__ import annotations

import os
from pathlib import Path

# The test problems are small: one BLAS/MKL thread each is faster than two, and spinning threads
# are ruinous when other processes share the cores. Set before numpy/MKL load (setdefault: a
# caller's explicit choice wins). Benchmarks set their own thread counts.
for _variable in ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS"):
    os.environ.setdefault(_variable, "1")

import pytest  # noqa: E402 (after the thread counts above)
import yaml  # noqa: E402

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
