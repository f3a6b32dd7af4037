"""Rule calibrate_fiber: papillary twitches -> calibrated 1D fibre law with uncertainty (Caruel
2013, Fig 3)."""

from cardiocal.calibrate.fiber import CalibrationSettings, calibrate
from cardiocal.calibrate.fiber_store import FiberCalibrationRecord
from cardiocal.calibrate.papillary_data import read_papillary
from cardiocal.io import Meta
from cardiocal.io.scriptlog import log_to
from cardiocal.muscle.config import law_from_config

snakemake = globals()["snakemake"]
log = log_to(snakemake.log[0])
fiber = dict(snakemake.params.fiber)
data = read_papillary(snakemake.input.twitches, snakemake.input.specimen)
result = calibrate(
    data,
    law_from_config(fiber["law"], snakemake.params.configfiles, "fiber.law"),
    CalibrationSettings.from_config(fiber),
)
meta = Meta(
    params={"fiber": fiber, "library": snakemake.params.library},
    inputs=(snakemake.input.twitches, snakemake.input.specimen),
)
record = FiberCalibrationRecord.of(result, data)
record.write(snakemake.output.h5, snakemake.output.json, meta)
for twitch in record.summary["twitches"]:
    log.info(
        "twitch %s: length rmse %.4g mm, force rmse %.4g mN",
        twitch,
        twitch["length_rmse_mm"],
        twitch["force_rmse_mn"],
    )
