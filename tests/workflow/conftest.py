"""Helpers of the workflow tests: a copy of the workflow to run in, and Snakemake's own output
parsed."""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
CHEAP_CONFIG = "tests/workflow/cheap_config.yaml"


def copy_workflow(destination: Path, source: Path = REPO) -> Path:
    """The workflow, its config and raw data (and the cheap test config), without results/, plus a
    snapshot of the package under ``src/``: :func:`snakemake` runs with it first on PYTHONPATH, so
    that edits made to the repository's package while a test runs do not reach the test's runs.
    ``source``: the repository, or an earlier copy (the same snapshot)."""
    destination.mkdir(parents=True, exist_ok=True)
    for folder in ("config", "workflow", "data/raw", "src/cardiocal"):
        shutil.copytree(
            source / folder, destination / folder, ignore=shutil.ignore_patterns("__pycache__")
        )
    (destination / "tests" / "workflow").mkdir(parents=True)
    for name in ("cheap_config.yaml", "cheap_sweep.tsv"):
        shutil.copy2(
            source / "tests" / "workflow" / name, destination / "tests" / "workflow" / name
        )
    return destination


def snakemake(
    workdir: Path, *arguments: str, check: bool = True, timeout: float = 3600
) -> subprocess.CompletedProcess:
    """Run Snakemake in ``workdir`` (its stdout and stderr captured); fail with its log tail."""
    result = subprocess.run(
        [sys.executable, "-m", "snakemake", *arguments],
        cwd=workdir,
        env=package_env(workdir),
        capture_output=True,
        text=True,
        timeout=timeout,
    )
    if check and result.returncode != 0:
        pytest.fail(
            f"snakemake {' '.join(arguments)} exited {result.returncode}:\n{result.stderr[-6000:]}"
        )
    return result


def package_env(workdir: Path) -> dict[str, str]:
    """The environment of a run in ``workdir``: its package snapshot first on PYTHONPATH."""
    return {
        **os.environ,
        "PYTHONPATH": os.pathsep.join(
            filter(None, [str(workdir / "src"), os.environ.get("PYTHONPATH")])
        ),
    }


def planned_jobs(dry_run_output: str) -> list[dict]:
    """The jobs of a Snakemake dry run (its printed job blocks): rule, inputs, outputs and
    wildcards."""
    jobs = []
    for block in re.split(r"\n(?=(?:local)?rule \w+:\n)", dry_run_output):
        head = re.match(r"(?:local)?rule (\w+):\n", block)
        if head is None:
            continue
        fields = dict(re.findall(r"^    (\w+): (.*)$", block, flags=re.MULTILINE))
        jobs.append(
            {
                "rule": head.group(1),
                "input": fields["input"].split(", ") if "input" in fields else [],
                "output": fields["output"].split(", ") if "output" in fields else [],
                "wildcards": fields.get("wildcards", ""),
                "reason": fields.get("reason", ""),
                "resources": fields.get("resources", ""),
            }
        )
    return jobs


@pytest.fixture
def workflow_copy(tmp_path) -> Path:
    return copy_workflow(tmp_path / "repo")


@pytest.fixture(scope="session")
def run_snakemake():
    """:func:`snakemake` (fixtures: the test files cannot import this conftest under importlib
    mode)."""
    return snakemake


@pytest.fixture(scope="session")
def jobs_of():
    """:func:`planned_jobs`."""
    return planned_jobs


@pytest.fixture(scope="session")
def copy_workflow_to():
    """:func:`copy_workflow`."""
    return copy_workflow


@pytest.fixture(scope="session")
def env_of():
    """:func:`package_env`."""
    return package_env
