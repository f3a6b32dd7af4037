"""The whole workflow's plan: every target of every stage for every case in config, cases as
config."""

from __future__ import annotations

import shutil

import pandas as pd
import yaml

RULES = {
    "segment_mri",
    "build_mesh",
    "plot_mesh",
    "fit_apex_motion",
    "plot_apex_motion",
    "screen_markers",
    "simulate_phantom",
    "compare_markers",
    "plot_phantom",
    "bsdir_strain",
    "calibrate_fiber",
    "plot_fiber",
    "simulate_cavity0d",
    "plot_cavity0d",
    "calibrate_cavity0d",
    "discrepancy_fiber",
    "discrepancy_phantom",
    "discrepancy_cavity0d",
    "summarize_findings",
    "caption_numbers",
    "all",
}


def expected_targets(config: dict) -> set[str]:
    """Every file rule all must build, written out from the config (not from the rules' code)."""
    results = config["results_dir"]
    cases = sorted(config["cases"])
    tagged = [case for case in cases if config["cases"][case].get("tagged")]
    files = {
        f"mesh/{name}"
        for name in (
            "segmentation.nii.gz",
            "level.nii.gz",
            "segmentation.json",
            "phantom.h5",
            "phantom.vtu",
            "quality.csv",
            "segmentation_slices.png",
            "mesh_tags.png",
        )
    }
    for case in cases:
        files |= {
            f"motion/case_{case}.h5",
            f"motion/case_{case}.png",
            f"fe/case_{case}.h5",
            f"fe/case_{case}_fields.xdmf",
            f"fe/case_{case}_fields.h5",
            f"compare/markers_case_{case}.json",
            f"compare/markers_case_{case}.png",
        }
    for case in tagged:
        files |= {
            f"strain/case_{case}.h5",
            f"strain/case_{case}.png",
            f"compare/strain_case_{case}.json",
        }
    files |= {
        f"fe/{name}.png"
        for name in ("cavity_volumes", "transmural_strains", "deformed_shape", "stress_section")
    }
    files |= {
        "fiber/calibration.h5",
        "fiber/calibration.json",
        "fiber/twitches.png",
        "fiber/hill.png",
    }
    files |= {
        f"cavity0d/{s}.{ext}" for s in config["cavity0d"]["sets"] for ext in ("h5", "json", "png")
    }
    files |= {f"cavity0d/pv_calibration.{ext}" for ext in ("h5", "json", "png")}
    files |= {
        "discrepancy/fiber.json",
        "discrepancy/fiber_residuals.png",
        "discrepancy/phantom.json",
        "discrepancy/phantom_fe_runs.h5",
        "discrepancy/phantom_residuals.png",
        "discrepancy/cavity0d.json",
        "discrepancy/cavity0d_residuals.png",
        "report/findings.rst",
    }
    snippets = [
        "volumes",
        "fe_fields",
        "fiber",
        "mesh",
        "discrepancy_phantom",
        "discrepancy_fiber",
        "discrepancy_cavity0d",
    ] + [f"{kind}_case_{case}" for kind in ("markers", "motion") for case in cases]
    snippets += (
        [f"strain_case_{case}" for case in tagged]
        + [f"cavity0d_{s}" for s in config["cavity0d"]["sets"]]
        + ["pv_calibration"]
    )
    files |= {f"report/numbers/{name}.rst" for name in snippets}
    return {f"{results}/{name}" for name in files}


def sweep_points(path) -> list[str]:
    table = pd.read_csv(path, sep="\t")
    return [f"candidate~{row.candidate}_value~{row.value}" for row in table.itertuples()]


def test_dry_run_lists_every_target_of_every_stage(workflow_copy, run_snakemake, jobs_of):
    config = yaml.safe_load((workflow_copy / "config" / "config.yaml").read_text())
    run = run_snakemake(workflow_copy, "--dry-run", "--forceall", "--cores", "2")
    jobs = jobs_of(run.stdout + run.stderr)
    assert {job["rule"] for job in jobs} == RULES
    planned = {path for job in jobs for path in job["output"]}
    missing = expected_targets(config) - planned
    assert not missing, sorted(missing)


def test_the_sweep_figure_is_built_on_request_one_run_a_case_and_point(
    workflow_copy, run_snakemake, jobs_of
):
    """The Paramspace sweep is not on the default targets (the discrepancy fits the FE model
    itself); asked for, its figure plans one FE run per case and row of
    config/sweeps/phantom.tsv."""
    config = yaml.safe_load((workflow_copy / "config" / "config.yaml").read_text())
    run = run_snakemake(
        workflow_copy,
        "--dry-run",
        "--forceall",
        "--cores",
        "2",
        "results/discrepancy/sweep_phantom.png",
    )
    jobs = jobs_of(run.stdout + run.stderr)
    points = sweep_points(workflow_copy / config["discrepancy_phantom"]["sweep"])
    planned = {path for job in jobs for path in job["output"]}
    assert {
        f"results/discrepancy/sweep/case_{case}/{point}.h5"
        for case in config["cases"]
        for point in points
    } <= planned
    assert (
        sum(job["rule"] == "sweep_phantom" for job in jobs)
        == len(config["cases"]) * len(points)
        == 2 * 4
    )


def test_a_case_added_to_config_needs_no_code_change(workflow_copy, run_snakemake, jobs_of):
    """Case C (its own copies of case A's files, no tagged series) is config only: every per-case
    rule plans a job for it, the strain stage skips it, and the cross-case rules read it."""
    raw = workflow_copy / "data" / "raw"
    shutil.copy2(raw / "markers" / "case_A.csv", raw / "markers" / "case_C.csv")
    override = workflow_copy / "case_c.yaml"
    override.write_text(
        yaml.safe_dump(
            {"cases": {"C": {"markers": "markers/case_C.csv", "drive_pressure_kpa": 137.9}}}
        )
    )
    run = run_snakemake(
        workflow_copy,
        "--dry-run",
        "--forceall",
        "--cores",
        "2",
        "--configfile",
        "config/config.yaml",
        str(override),
    )
    jobs = jobs_of(run.stdout + run.stderr)
    for_c = {job["rule"] for job in jobs if "case=C" in job["wildcards"]}
    assert for_c == {
        "fit_apex_motion",
        "plot_apex_motion",
        "screen_markers",
        "simulate_phantom",
        "compare_markers",
    }
    planned = {path for job in jobs for path in job["output"]}
    assert "results/compare/markers_case_C.json" in planned and "results/fe/case_C.h5" in planned
    assert not any("strain/case_C" in path for path in planned)
    (phantom,) = [job for job in jobs if job["rule"] == "discrepancy_phantom"]
    assert "results/motion/case_C.h5" in phantom["input"], (
        phantom
    )  # the FE runs of the discrepancy cover case C


def test_every_caption_include_is_a_planned_snippet(workflow_copy, run_snakemake, jobs_of):
    """The captions' `.. include::` lines, for every case and 0D set, name files that rules
    caption_numbers and summarize_findings (the front page) write."""
    import re

    config = yaml.safe_load((workflow_copy / "config" / "config.yaml").read_text())
    run = run_snakemake(workflow_copy, "--dry-run", "--forceall", "--cores", "2")
    numbers = [
        path
        for job in jobs_of(run.stdout + run.stderr)
        if job["rule"] in ("caption_numbers", "summarize_findings")
        for path in job["output"]
    ]
    values = {"case": sorted(config["cases"]), "set": config["cavity0d"]["sets"]}
    included = 0
    for caption in sorted((workflow_copy / "workflow" / "report").glob("*.rst")):
        for line in re.findall(r"^\.\. include:: (.*)$", caption.read_text(), flags=re.MULTILINE):
            path = line.replace('{{ snakemake.config["results_dir"] }}', config["results_dir"])
            wildcard = re.search(r"\{\{ snakemake\.wildcards\.(\w+) \}\}", path)
            for value in values[wildcard.group(1)] if wildcard else [None]:
                name = path if wildcard is None else path.replace(wildcard.group(0), value)
                if caption.name == "strain.rst" and not config["cases"][value].get("tagged"):
                    continue
                assert name in numbers, (caption.name, name)
                included += 1
    assert included >= 12


def test_the_paper_preset_overlay_plans_the_phantom_simulation_apart(
    workflow_copy, run_snakemake, jobs_of
):
    """config/presets/paper.yaml over the main config: the phantom chain is planned into
    results/paper/ (the default results are kept), with the memory and run time the paper-size
    cycle needs (measured 6.1-6.5 GB and 51-60 min on one thread) and the main config's
    elsewhere."""
    targets = [f"results/paper/compare/markers_case_{case}.json" for case in ("A", "B")] + [
        "results/paper/fe/cavity_volumes.png"
    ]
    run = run_snakemake(
        workflow_copy,
        "--dry-run",
        "--cores",
        "2",
        *targets,
        "--configfile",
        "config/config.yaml",
        "config/presets/paper.yaml",
    )
    jobs = jobs_of(run.stdout + run.stderr)
    assert {job["rule"] for job in jobs} == {
        "segment_mri",
        "build_mesh",
        "fit_apex_motion",
        "screen_markers",
        "simulate_phantom",
        "compare_markers",
        "plot_phantom",
    }
    assert all(path.startswith("results/paper/") for job in jobs for path in job["output"])
    simulations = [job for job in jobs if job["rule"] == "simulate_phantom"]
    assert len(simulations) == 2
    for job in simulations:
        assert "mem_mb=8000" in job["resources"] and "runtime=90" in job["resources"], job[
            "resources"
        ]
    mesh = next(job for job in jobs if job["rule"] == "build_mesh")
    assert "mem_mb=600" in mesh["resources"] and "runtime=5" in mesh["resources"], mesh["resources"]


def test_the_strain_witness_preset_fits_the_strains_with_their_registration_error(
    workflow_copy, run_snakemake, jobs_of
):
    """config/presets/strain_witness.yaml over the main config: the phantom discrepancy, planned
    into results/strain_witness/ (the default results are kept), reads the sector strains of
    every tagged case, which rule bsdir_strain writes there with the run time its
    registration-error draws need (40 min, against 9 without them)."""
    run = run_snakemake(
        workflow_copy,
        "--dry-run",
        "--cores",
        "2",
        "results/strain_witness/discrepancy/phantom.json",
        "--configfile",
        "config/config.yaml",
        "config/presets/strain_witness.yaml",
    )
    jobs = jobs_of(run.stdout + run.stderr)
    assert all(path.startswith("results/strain_witness/") for job in jobs for path in job["output"])
    (discrepancy,) = [job for job in jobs if job["rule"] == "discrepancy_phantom"]
    strains = {f"results/strain_witness/strain/case_{case}.h5" for case in ("A", "B")}
    assert strains <= set(discrepancy["input"]), discrepancy["input"]
    registrations = [job for job in jobs if job["rule"] == "bsdir_strain"]
    assert {p for job in registrations for p in job["output"]} >= strains
    assert all("runtime=40" in job["resources"] for job in registrations), registrations


def test_the_workflow_refuses_a_misspelt_candidate_before_any_job(workflow_copy, run_snakemake):
    overlay = workflow_copy / "bad.yaml"
    overlay.write_text(yaml.safe_dump({"discrepancy_phantom": {"candidates": ["base_complience"]}}))
    run = run_snakemake(
        workflow_copy, "--cores", "1", "--configfile", "config/config.yaml", "bad.yaml", check=False
    )
    assert run.returncode != 0
    lines = [
        line
        for line in (run.stdout + run.stderr).splitlines()
        if "discrepancy_phantom.candidates" in line
    ]
    assert lines and lines[0].startswith(
        "bad.yaml: discrepancy_phantom.candidates: expected a non-empty list"
    ), lines  # the overlay that set it
    assert not (workflow_copy / "results").exists()


def test_bad_input_inside_a_rule_prints_its_one_line_on_the_console(workflow_copy, run_snakemake):
    """A reader's error inside a rule (a twitch row with a force that is not a number) reaches the
    console as its single ``file: field: problem`` line, without the script's traceback, and the
    rule's output is not written."""
    twitches = workflow_copy / "data" / "raw" / "papillary" / "twitches.csv"
    lines = twitches.read_text().splitlines()
    lines[5] = ",".join(lines[5].split(",")[:-1] + ["twelve"])
    twitches.write_text("\n".join(lines) + "\n")
    run = run_snakemake(
        workflow_copy, "--cores", "1", "results/fiber/calibration.json", check=False
    )
    console = run.stdout + run.stderr
    assert run.returncode != 0
    ours = [line for line in console.splitlines() if line.startswith("cardiocal: ")]
    assert len(ours) == 1 and "twitches.csv" in ours[0] and "force_mn" in ours[0], console[-3000:]
    assert "Traceback" not in console
    assert not (workflow_copy / "results" / "fiber" / "calibration.json").exists()


def test_a_misspelt_config_key_is_refused_before_any_job(workflow_copy, run_snakemake):
    overlay = workflow_copy / "typo.yaml"
    overlay.write_text("discrepancy_fiber:\n  max_nfevv: 3\n")
    run = run_snakemake(
        workflow_copy,
        "--cores",
        "1",
        "--configfile",
        "config/config.yaml",
        "typo.yaml",
        check=False,
    )
    assert run.returncode != 0
    console = run.stdout + run.stderr
    lines = [line for line in console.splitlines() if "max_nfevv" in line]
    assert (
        lines
        and "typo.yaml: discrepancy_fiber.max_nfevv: unknown key (did you mean 'max_nfev'?)"
        in lines[0]
        and "config/config.yaml" not in lines[0]
    ), console[-2000:]
    assert "Failed validating" not in console  # not Snakemake's dump of the schema
    assert not (workflow_copy / "results").exists()


def test_a_nan_in_the_config_is_refused_before_any_job(workflow_copy, run_snakemake):
    overlay = workflow_copy / "nan.yaml"
    overlay.write_text("fiber:\n  time_step_s: .nan\n")
    run = run_snakemake(
        workflow_copy, "--cores", "1", "--configfile", "config/config.yaml", "nan.yaml", check=False
    )
    assert run.returncode != 0
    lines = [line for line in (run.stdout + run.stderr).splitlines() if "fiber.time_step_s" in line]
    assert (
        lines
        and "nan.yaml: fiber.time_step_s: not a finite number: nan" in lines[0]
        and "config/config.yaml" not in lines[0]
    ), (run.stdout + run.stderr)[-2000:]
    assert not (workflow_copy / "results").exists()
