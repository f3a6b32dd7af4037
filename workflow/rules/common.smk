# Helpers shared by the rules: paths into the configured raw-data folder, the library code a rule
# runs as a param (a change in src/cardiocal reruns the rules whose script imports it), and the
# final targets.
import os
from pathlib import Path

import pandas as pd
from snakemake.utils import Paramspace

import cardiocal
from cardiocal.calibrate.cavity import check_cavity_config
from cardiocal.calibrate.fiber import check_fiber_settings
from cardiocal.discrepancy import check_candidates
from cardiocal.errors import InputError
from cardiocal.io.tables import defining_file
from cardiocal.motion.stage import check_motion_settings
from cardiocal.provenance import script_source_hash

RAW = Path(config["data_dir"])
RESULTS = Path(config["results_dir"])
CASES = list(config["cases"])
# the cases with a tagged-MRI series (rule bsdir_strain, the phantom discrepancy's strain witness)
TAGGED_CASES = [case for case in CASES if config["cases"][case].get("tagged")]
SCRIPTS = Path(workflow.basedir) / "scripts"
# memory (MB) and run time (min) of the rules whose needs grow with the mesh (config rule_resources)
RULE_RESOURCES = config["rule_resources"]
# the config sections more than one rules file reads
FE = config["phantom_fe"]
DP = config["discrepancy_phantom"]
# the phantom discrepancy's FE sweep (rules sweep_phantom and plot_sweep_phantom)
PHANTOM_SWEEP = Paramspace(pd.read_csv(DP["sweep"], sep="\t"), filename_params="*")
# the config files this run reads, as a user's error message names them
CONFIG_FILES = list(dict.fromkeys(map(os.path.relpath, workflow.configfiles)))
CONFIG_SOURCE = " + ".join(CONFIG_FILES)
# the discrepancy stage's candidate lists, the calibration's parameter names and bounds and the 0D
# circulation, checked before any job runs (one line naming the key and the config file that set it;
# the Snakefile has checked the schema and the numbers)
try:
    check_candidates(config)
    check_fiber_settings(config)
    check_motion_settings(config)
    check_cavity_config(config)
except InputError as error:  # name the config file that set the key
    raise InputError(
        defining_file(error.field, CONFIG_FILES), error.field, error.problem
    ) from None


wildcard_constraints:
    case="|".join(CASES),


def raw(relative):
    """Path of a raw file, relative to the configured data folder."""
    return str(RAW / relative)


def library(script):
    """Param `library`: the package version and the hash of the package modules that
    workflow/scripts/<script>.py imports, transitively (cardiocal.provenance)."""
    return {
        "version": cardiocal.__version__,
        "source_hash": script_source_hash(SCRIPTS / f"{script}.py"),
    }


def case_file(kind):
    """Input function: the raw file of a given kind for the current case (from config)."""
    return lambda wildcards: raw(config["cases"][wildcards.case][kind])


# Input functions of the rules (kept here: `snakemake --lint` asks rules files not to mix rules and
# functions).


def mesh_inputs(wildcards):
    """The segmentation's grey-level function, or the user's mesh when mesh.source is 'file'."""
    if config["mesh"]["source"] == "file":
        if not config["mesh"]["import"].get("path"):
            raise ValueError(
                "config/config.yaml: mesh.import.path: required when mesh.source is 'file'"
            )
        return {"user_mesh": raw(config["mesh"]["import"]["path"])}
    return {"level": RESULTS / "mesh" / "level.nii.gz"}


def refined_mesh_settings():
    """Param `settings` of rule build_refined_mesh: the mesh preset's, its element size divided by
    discrepancy_phantom.mesh_error.refinement."""
    preset = config["mesh"]["presets"][config["mesh"]["preset"]]
    return {
        **config["mesh"]["surface"],
        **preset,
        "element_size_mm": preset["element_size_mm"] / DP["mesh_error"]["refinement"],
    }


def refined_mesh_input(wildcards):
    """The finer mesh of the phantom discrepancy's mesh error, none when it is off."""
    if not DP["mesh_error"]["refine"]:
        return {}
    if config["mesh"]["source"] == "file":
        raise ValueError(
            "config/config.yaml: discrepancy_phantom.mesh_error.refine: needs mesh.source "
            "'segmentation' (an imported mesh cannot be refined); set it to false"
        )
    return {"refined_mesh": RESULTS / "mesh" / "refined" / "phantom.h5"}


def segmentation_mask(wildcards):
    """The segmentation mask to outline, none when the mesh was imported."""
    return (
        []
        if config["mesh"]["source"] == "file"
        else [RESULTS / "mesh" / "segmentation.nii.gz"]
    )


def cavity_law_input(wildcards):
    """The calibrated set reads the fibre calibration; the paper set uses config fiber.law."""
    if wildcards.set == "calibrated":
        return {"calibration": RESULTS / "fiber" / "calibration.json"}
    return {}


# Each stage's rules file appends its final outputs here; `rule all` (in the Snakefile) asks for them.
FINAL_TARGETS = []
