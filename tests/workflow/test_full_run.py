"""The whole workflow run for real, at a cheap configuration (tests/workflow/cheap_config.yaml).

One full run in a temporary copy of the workflow is the reference. After it: a changed fibre
parameter reruns exactly the fibre, 0D, fibre-discrepancy and report rules, a changed marker
spline setting reruns the apex motion, the markers and what reads them but not the MRI, mesh,
fibre or 0D rules (Snakemake's own dry run says so, with its reasons), and no change reruns
nothing. A second full build in
another copy, killed with SIGKILL in the middle of the FE rule (simulate_phantom) and restarted
with ``--rerun-incomplete``, gives identical numbers in every HDF5 dataset and attribute
(``/meta`` holds no timestamps: package version, source hash, config hash, params and input
checksums) and identical JSON summaries. Both builds run a snapshot of the package (conftest).
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import h5py
import numpy as np
import pytest
import yaml

pytestmark = pytest.mark.slow

CHEAP = "tests/workflow/cheap_config.yaml"


@pytest.fixture(scope="module")
def reference(tmp_path_factory, run_snakemake, copy_workflow_to):
    """The workflow run once, fully, in a copy. CARDIOCAL_WORKFLOW_REFERENCE may name a copy an
    earlier run of this module built (it holds its own package snapshot) to reuse it."""
    if os.environ.get("CARDIOCAL_WORKFLOW_REFERENCE"):
        return Path(os.environ["CARDIOCAL_WORKFLOW_REFERENCE"])
    workdir = copy_workflow_to(tmp_path_factory.mktemp("reference") / "repo")
    run_snakemake(workdir, "--cores", "2", "--configfile", CHEAP, timeout=4 * 3600)
    return workdir


def hdf5_contents(path: Path) -> dict[str, object]:
    """Every dataset's values and every attribute of a file, by path."""
    items: dict[str, object] = {}
    with h5py.File(path, "r") as handle:

        def visit(name, obj):
            for key, value in obj.attrs.items():
                items[f"{name}@{key}"] = value
            if isinstance(obj, h5py.Dataset):
                items[name] = obj[()]

        for key, value in handle.attrs.items():
            items[f"/@{key}"] = value
        handle.visititems(visit)
    return items


def assert_same_results(expected_dir: Path, actual_dir: Path, pattern: str = "**/*.h5") -> int:
    """Every HDF5 file under ``expected_dir/results`` has a twin with identical contents; the JSON
    summaries too. Returns the number of HDF5 datasets and attributes compared."""
    compared = 0
    files = sorted((expected_dir / "results").glob(pattern))
    assert files, f"no {pattern} under {expected_dir / 'results'}"
    for path in files:
        twin = actual_dir / path.relative_to(expected_dir)
        expected, actual = hdf5_contents(path), hdf5_contents(twin)
        assert sorted(actual) == sorted(expected), path.name
        for name, value in expected.items():
            np.testing.assert_array_equal(
                np.asarray(actual[name]),
                np.asarray(value),
                err_msg=f"{path.relative_to(expected_dir)}: {name}",
            )
        compared += len(expected)
    if pattern == "**/*.h5":
        for path in sorted((expected_dir / "results").glob("**/*.json")):
            twin = actual_dir / path.relative_to(expected_dir)
            assert json.loads(twin.read_text()) == json.loads(path.read_text()), path.name
    return compared


def planned_with(reference: Path, overlay: dict, run_snakemake, jobs_of) -> list[dict]:
    """The jobs a dry run plans with ``overlay`` written over the reference's cheap config, under
    its own name (the rules that name their config files in their params, for one-line errors,
    would otherwise rerun for the new name alone), restored afterwards."""
    path = reference / CHEAP
    original = path.read_text()
    try:
        path.write_text(yaml.safe_dump(overlay, sort_keys=False))
        dry = run_snakemake(reference, "--dry-run", "--cores", "2", "--configfile", CHEAP)
    finally:
        path.write_text(original)
    return [job for job in jobs_of(dry.stdout + dry.stderr) if job["rule"] != "all"]


def test_no_change_reruns_nothing(reference, run_snakemake, jobs_of):
    dry = run_snakemake(reference, "--dry-run", "--cores", "2", "--configfile", CHEAP)
    assert jobs_of(dry.stdout + dry.stderr) == []
    assert "Nothing to be done" in dry.stdout + dry.stderr
    # (not --list-changes params: Snakemake 9.27.1 lists one output of every job there, changed or
    # not; the dry run above applies the params trigger itself)
    for trigger in ("code", "input"):
        listed = run_snakemake(
            reference, "--cores", "2", "--list-changes", trigger, "--configfile", CHEAP
        )
        assert listed.stdout.strip() == "", (trigger, listed.stdout)


def test_a_fibre_parameter_reruns_only_the_fibre_side(reference, run_snakemake, jobs_of):
    """fiber.law.passive.eta_pa_s (the viscosity, fixed in the calibration, used by the 0D paper
    set): the calibration, its figure, both 0D sets, the PV calibration and the 0D discrepancy
    (their muscle is the calibrated fibre's), the fibre discrepancy and the front page."""
    cheap = yaml.safe_load((reference / CHEAP).read_text())
    law = yaml.safe_load((reference / "config" / "config.yaml").read_text())["fiber"]["law"]
    cheap.setdefault("fiber", {})["law"] = {
        "passive": {**law["passive"], "eta_pa_s": 1.2 * law["passive"]["eta_pa_s"]}
    }
    planned = planned_with(reference, cheap, run_snakemake, jobs_of)
    jobs = {(job["rule"], job["wildcards"]) for job in planned}
    assert jobs == {
        ("calibrate_fiber", ""),
        ("plot_fiber", ""),
        ("discrepancy_fiber", ""),
        ("summarize_findings", ""),
        ("caption_numbers", ""),
        ("simulate_cavity0d", "set=paper"),
        ("simulate_cavity0d", "set=calibrated"),
        ("plot_cavity0d", "set=paper"),
        ("plot_cavity0d", "set=calibrated"),
        ("calibrate_cavity0d", ""),
        ("discrepancy_cavity0d", ""),
    }
    # Snakemake's reasons: the params trigger for the calibration and the paper 0D set (its params
    # hold fiber.law; the calibrated set's too, but Snakemake names its updated input first); every
    # other job reruns because its inputs change
    by_params = {
        (job["rule"], job["wildcards"]) for job in planned if "Params have changed" in job["reason"]
    }
    assert by_params == {("calibrate_fiber", ""), ("simulate_cavity0d", "set=paper")}
    assert all(
        "Input files updated by another job" in job["reason"]
        for job in planned
        if (job["rule"], job["wildcards"]) not in by_params
    )


def test_a_marker_spline_setting_reruns_only_the_marker_side(reference, run_snakemake, jobs_of):
    """motion.spline.outlier_threshold_sd (the robust spline of every marker track): the apex
    motion and markers 1-4 of each case rerun because their params changed, and everything that
    reads them after; the MRI, the mesh, the fibre and the 0D ventricle do not."""
    cheap = yaml.safe_load((reference / CHEAP).read_text())
    spline = yaml.safe_load((reference / "config" / "config.yaml").read_text())["motion"]["spline"]
    cheap.setdefault("motion", {})["spline"] = {
        **spline,
        "outlier_threshold_sd": 0.8 * spline["outlier_threshold_sd"],
    }
    planned = planned_with(reference, cheap, run_snakemake, jobs_of)
    rules = {job["rule"] for job in planned}
    cases = sorted(yaml.safe_load((reference / "config" / "config.yaml").read_text())["cases"])
    by_params = {
        (job["rule"], job["wildcards"]) for job in planned if "Params have changed" in job["reason"]
    }
    assert by_params == {
        (rule, f"case={case}") for rule in ("fit_apex_motion", "screen_markers") for case in cases
    }
    assert {"simulate_phantom", "compare_markers", "discrepancy_phantom"} <= rules
    assert not rules & {
        "segment_mri",
        "build_mesh",
        "plot_mesh",
        "calibrate_fiber",
        "plot_fiber",
        "discrepancy_fiber",
        "simulate_cavity0d",
        "plot_cavity0d",
        "calibrate_cavity0d",
        "discrepancy_cavity0d",
    }, rules
    assert all(
        "Input files updated by another job" in job["reason"]
        for job in planned
        if (job["rule"], job["wildcards"]) not in by_params
    )


def test_a_rebuild_killed_in_the_fe_rule_and_restarted_gives_identical_numbers(
    reference, tmp_path, run_snakemake, copy_workflow_to, env_of
):
    """A second full build in another copy (the same package snapshot), killed with SIGKILL in the
    middle of case A's FE job and restarted with ``--rerun-incomplete``, ends with every HDF5
    dataset and attribute, and every JSON summary, identical to the uninterrupted reference build:
    each job is deterministic, and the killed job leaves nothing a restart would take for a
    result."""
    workdir = copy_workflow_to(tmp_path / "repo", reference)
    target = "results/fe/case_A.h5"
    # When to kill: a quarter of the reference job's CPU time after the job starts. The job runs
    # on at most 2 threads, so it needs at least half its CPU time of wall time: it is still
    # running.
    header, values = (
        line.split("\t")
        for line in (reference / "results/benchmarks/simulate_phantom/case_A.tsv")
        .read_text()
        .splitlines()[:2]
    )
    fe_cpu_seconds = float(dict(zip(header, values, strict=True))["cpu_time"])
    log = workdir / "results/logs/simulate_phantom/case_A.log"
    process = subprocess.Popen(
        [sys.executable, "-m", "snakemake", "--cores", "2", "--configfile", CHEAP],
        cwd=workdir,
        env=env_of(workdir),
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        start_new_session=True,
    )
    deadline = time.monotonic() + 3600
    while not log.exists():
        assert process.poll() is None and time.monotonic() < deadline, "the FE job did not start"
        time.sleep(0.2)
    time.sleep(0.25 * fe_cpu_seconds)
    assert process.poll() is None and not (workdir / target).exists(), (
        "the FE job finished before the kill"
    )
    # Snakemake and the jobs' scripts: the whole process group
    os.killpg(process.pid, signal.SIGKILL)
    process.wait()
    assert not (
        workdir / target
    ).exists()  # the atomic writer leaves at most case_A.h5.<pid>.<random>.tmp

    # the killed Snakemake left its lock: unlock, then --rerun-incomplete finishes the build
    locked = run_snakemake(workdir, "--cores", "2", "--configfile", CHEAP, check=False)
    assert locked.returncode != 0 and "unlock" in locked.stderr
    run_snakemake(workdir, "--cores", "2", "--unlock", "--configfile", CHEAP)
    run_snakemake(
        workdir, "--cores", "2", "--configfile", CHEAP, "--rerun-incomplete", timeout=4 * 3600
    )
    assert assert_same_results(reference, workdir) > 100
