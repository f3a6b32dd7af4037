# cardiocal: measured heart-mechanics data -> simulation -> discrepancy, cause, extension, gain.
import os

from snakemake.utils import min_version, validate

from cardiocal.io import check_config

min_version("9.0")


configfile: "config/config.yaml"


# one line naming the key and the config files (a misspelt key, a NaN) before Snakemake's own
# validation, which sets the defaults
check_config(
    config,
    "config/schema.yaml",
    list(dict.fromkeys(map(os.path.relpath, workflow.configfiles))),
)
validate(config, "config/schema.yaml")


report: "workflow/report/workflow.rst"


include: "workflow/rules/common.smk"
include: "workflow/rules/motion.smk"
include: "workflow/rules/fiber.smk"
include: "workflow/rules/discrepancy_fiber.smk"
include: "workflow/rules/cavity.smk"
include: "workflow/rules/discrepancy_cavity0d.smk"
include: "workflow/rules/mesh.smk"
include: "workflow/rules/fe.smk"
include: "workflow/rules/discrepancy_phantom.smk"
include: "workflow/rules/strain.smk"
include: "workflow/rules/sweep.smk"
include: "workflow/rules/report.smk"


rule all:
    input:
        FINAL_TARGETS,
