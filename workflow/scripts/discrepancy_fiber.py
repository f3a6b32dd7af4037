"""Rule discrepancy_fiber: what the calibrated 1D fibre gets wrong about the twitches, the cause,
the extension and its gain."""

from cardiocal.calibrate.fiber_store import read_calibrated_law
from cardiocal.calibrate.papillary_data import read_papillary
from cardiocal.discrepancy.fiber import FiberDiscrepancySettings, analyse_fiber
from cardiocal.discrepancy.report_store import write_discrepancy
from cardiocal.io import Meta
from cardiocal.io.scriptlog import log_to
from cardiocal.plots.discrepancy_fiber import plot_discrepancy_fiber

snakemake = globals()["snakemake"]
log = log_to(snakemake.log[0])
section = dict(snakemake.params.discrepancy_fiber)
data = read_papillary(snakemake.input.twitches, snakemake.input.specimen)
law = read_calibrated_law(snakemake.input.calibration)
result = analyse_fiber(
    data, law, FiberDiscrepancySettings.from_config(section, snakemake.params.configfiles)
)
payload = result.as_dict()
inputs = (snakemake.input.twitches, snakemake.input.specimen, snakemake.input.calibration)
write_discrepancy(
    snakemake.output.json,
    payload,
    Meta(params={"discrepancy_fiber": section, "library": snakemake.params.library}, inputs=inputs),
)
plot_discrepancy_fiber(snakemake.output.figure, result)
for entry in payload["ranking"]:
    log.info(
        "candidate %s: score %.4g, held-out RMSE %s",
        entry["name"],
        entry["score"],
        entry.get("heldout_rmse"),
    )
log.info("%s", payload["sentence"])
