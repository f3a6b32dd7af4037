# Helpers shared by the rules: paths into the configured raw-data folder, the library's version
# as a param (a change in src/cardiocal reruns what it touches), and the final targets.
from pathlib import Path

import cardiocal

RAW = Path(config["data_dir"])
RESULTS = Path(config["results_dir"])
CASES = list(config["cases"])
LIBRARY = {"version": cardiocal.__version__, "source_hash": cardiocal.source_hash()}


wildcard_constraints:
    case="|".join(CASES),


def raw(relative):
    """Path of a raw file, relative to the configured data folder."""
    return str(RAW / relative)


def case_file(kind):
    """Input function: the raw file of a given kind for the current case (from config)."""
    return lambda wildcards: raw(config["cases"][wildcards.case][kind])


# Each stage's rules file appends its final outputs here; `rule all` (in the Snakefile) asks for them.
FINAL_TARGETS = []
