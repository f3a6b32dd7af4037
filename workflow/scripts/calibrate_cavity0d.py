"""Rule calibrate_cavity0d: the 0D ventricle calibrated on the measured pressure-volume loop (Caruel
2013, section 2.1)."""

from cardiocal.calibrate.cavity import PVCalibrationSettings, calibrate_pv_loop
from cardiocal.calibrate.fiber_store import read_calibrated_law
from cardiocal.calibrate.pv_data import read_pv_loop
from cardiocal.calibrate.pv_store import PVCalibrationRecord
from cardiocal.io import Meta
from cardiocal.io.scriptlog import log_to
from cardiocal.plots.cavity import plot_pv_calibration

snakemake = globals()["snakemake"]
log = log_to(snakemake.log[0])
section = dict(snakemake.params.cavity0d)
recording = read_pv_loop(snakemake.input.loop, snakemake.input.subject)
law = read_calibrated_law(snakemake.input.calibration)
log.info("calibrating the 0D model on %.1f beats of %s", recording.beats, snakemake.input.loop)
calibration = calibrate_pv_loop(
    recording,
    section,
    law,
    PVCalibrationSettings.from_config(section),
    snakemake.params.configfiles,
)
record = PVCalibrationRecord.of(calibration, recording)
meta = Meta(
    params={"cavity0d": section, "library": snakemake.params.library}, inputs=tuple(snakemake.input)
)
record.write(snakemake.output.h5, snakemake.output.json, meta)
plot_pv_calibration(snakemake.output.figure, record)
log.info("%s", record.summary["sentence"])
