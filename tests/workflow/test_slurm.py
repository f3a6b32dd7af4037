"""The workflow on a real Slurm cluster: profiles/slurm with snakemake-executor-plugin-slurm.

A single-node cluster (Debian's slurm-wlm and munge, started by slurm_single_node.sh beside this
file) runs rule fit_apex_motion for case A in a temporary copy of the repository. The test shows
that the job went through Slurm with the rule's own resources (threads -> CPUs, mem_mb -> memory,
runtime -> time limit) and that the result equals the library's answer computed in this process.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import h5py
import numpy as np
import pytest
import yaml

import cardiocal
from cardiocal.motion import run_fit_apex_motion

REPO = Path(__file__).resolve().parents[2]
CLUSTER_SCRIPT = Path(__file__).with_name("slurm_single_node.sh")
TARGET = "results/motion/case_A.h5"


def test_profile_plans_the_workflow(repo_root):
    """profiles/slurm parses with the pinned Snakemake and plugin, and plans every target."""
    result = subprocess.run(
        [
            sys.executable,
            "-m",
            "snakemake",
            "--profile",
            "profiles/slurm",
            "-n",
            "--forceall",
            "--quiet",
            "rules",
        ],
        cwd=repo_root,
        capture_output=True,
        text=True,
    )
    assert result.returncode == 0, result.stderr[-3000:]
    assert "Using profile profiles/slurm" in result.stdout + result.stderr
    assert "fit_apex_motion" in result.stdout


@pytest.fixture(scope="module")
def slurm_env():
    """Start the single-node cluster; yield the environment that reaches it; stop it."""
    if os.geteuid() != 0:
        pytest.skip(
            "the single-node Slurm cluster is installed and started as root; not running as root"
        )
    # Short path: the munge socket lives in it (Unix socket paths are limited to 108 bytes).
    state = Path(tempfile.mkdtemp(prefix="cc-slurm-", dir="/tmp"))
    started = subprocess.run(
        ["bash", str(CLUSTER_SCRIPT), "start", str(state)],
        capture_output=True,
        text=True,
        timeout=900,
    )
    try:
        if started.returncode != 0:
            pytest.fail(
                "single-node Slurm did not start (exit "
                f"{started.returncode}):\n{started.stderr[-4000:]}"
            )
        yield {**os.environ, "SLURM_CONF": str(state / "slurm.conf")}
    finally:
        stopped = subprocess.run(
            ["bash", str(CLUSTER_SCRIPT), "stop", str(state)],
            capture_output=True,
            text=True,
            timeout=120,
        )
        shutil.rmtree(state, ignore_errors=True)
        assert stopped.returncode == 0, stopped.stderr


def copy_of_repository(destination: Path) -> Path:
    """The workflow and its raw data, without the developer's results/."""
    for folder in ("config", "workflow", "data/raw", "profiles"):
        shutil.copytree(REPO / folder, destination / folder)
    return destination


def slurm_job(job_id: str, env: dict) -> dict[str, str]:
    """`scontrol show job` of a job as a dict (finished jobs stay for MinJobAge = 300 s)."""
    line = subprocess.run(
        ["scontrol", "--oneliner", "show", "job", job_id],
        env=env,
        capture_output=True,
        text=True,
        check=True,
    ).stdout
    return dict(field.split("=", 1) for field in line.split() if "=" in field)


@pytest.mark.slow
def test_fit_apex_motion_runs_as_a_slurm_job(slurm_env, tmp_path):
    workdir = copy_of_repository(tmp_path / "repo")
    run = subprocess.run(
        [
            sys.executable,
            "-m",
            "snakemake",
            "--profile",
            "profiles/slurm",
            # this cluster has no slurmdbd: job states come from squeue (MinJobAge = 300 s)
            "--slurm-status-command",
            "squeue",
            "--slurm-init-seconds-before-status-checks",
            "5",
            "--latency-wait",
            "5",
            TARGET,
        ],
        cwd=workdir,
        env=slurm_env,
        capture_output=True,
        text=True,
        timeout=600,
    )
    slurm_logs = "\n".join(
        p.read_text() for p in sorted((workdir / ".snakemake" / "slurm_logs").rglob("*.log"))
    )
    assert run.returncode == 0, (
        f"{run.stderr[-6000:]}\n--- slurm job logs ---\n{slurm_logs[-4000:]}"
    )

    # The job went through Slurm: the run's jobs are those named by its run ID.
    run_id = re.search(r"SLURM run ID: (\S+)", run.stderr).group(1)
    listed = subprocess.run(
        ["squeue", "--states=all", "--noheader", "--format=%i|%T", f"--name={run_id}"],
        env=slurm_env,
        capture_output=True,
        text=True,
        check=True,
    ).stdout.split()
    assert len(listed) == 1, listed
    job_id, state = listed[0].split("|")
    assert state == "COMPLETED"

    # ... with the rule's own resources (threads: 1, mem_mb: 500, runtime: 5 minutes), in the copy.
    job = slurm_job(job_id, slurm_env)
    assert job["NumCPUs"] == "1"
    assert job["MinMemoryNode"] == "500M"
    assert job["TimeLimit"] == "00:05:00"
    assert Path(job["WorkDir"]) == workdir

    # The cluster's result is the library's answer for the same inputs and params.
    config = yaml.safe_load((workdir / "config" / "config.yaml").read_text())
    motion = config["motion"]
    params = {
        key: motion[key]
        for key in ("apex_marker", "w_cameras", "cycle_period_s", "grid_step_s", "spline")
    }
    params["library"] = {"version": cardiocal.__version__, "source_hash": cardiocal.source_hash()}
    raw = workdir / config["data_dir"]
    local = tmp_path / "local.h5"
    run_fit_apex_motion(
        raw / config["cases"]["A"]["markers"], raw / motion["cameras"], local, "A", params
    )
    with h5py.File(workdir / TARGET) as cluster_file, h5py.File(local) as local_file:
        names = []
        local_file.visititems(
            lambda name, item: names.append(name) if isinstance(item, h5py.Dataset) else None
        )
        assert "w_mm" in names and "theta_rad" in names
        for name in names:
            expected, got = local_file[name][()], cluster_file[name][()]
            if expected.dtype.kind == "f":
                np.testing.assert_allclose(got, expected, rtol=1e-12, atol=0.0, err_msg=name)
            else:
                np.testing.assert_array_equal(got, expected, err_msg=name)
        # The rule's params reached the job (the library's source hash is left out: it is taken
        # when Snakemake starts, and may differ from this process's while sources are edited).
        cluster_params, local_params = (
            json.loads(f["meta"].attrs["params_json"]) for f in (cluster_file, local_file)
        )
        assert cluster_params.pop("library")["version"] == local_params.pop("library")["version"]
        assert cluster_params == local_params
