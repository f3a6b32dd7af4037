"""Rule discrepancy_cavity0d: what the calibrated 0D ventricle gets wrong about the PV recording,
the cause, the extension and its gain."""

from cardiocal.calibrate.cavity import initial_values
from cardiocal.calibrate.fiber_store import read_calibrated_law
from cardiocal.calibrate.pv_data import read_pv_loop
from cardiocal.calibrate.pv_store import PVCalibrationRecord
from cardiocal.discrepancy.cavity0d import CavityDiscrepancySettings, analyse_cavity
from cardiocal.discrepancy.report_store import write_discrepancy
from cardiocal.io import Meta
from cardiocal.io.scriptlog import log_to
from cardiocal.plots.discrepancy_cavity0d import plot_discrepancy_cavity0d

snakemake = globals()["snakemake"]
log = log_to(snakemake.log[0])
section, cavity = dict(snakemake.params.discrepancy_cavity0d), dict(snakemake.params.cavity0d)
recording = read_pv_loop(snakemake.input.loop, snakemake.input.subject)
law = read_calibrated_law(snakemake.input.calibration)
calibrated = PVCalibrationRecord.read(snakemake.input.pv_h5, snakemake.input.pv_json).summary[
    "parameters"
]
start = {
    **initial_values(cavity, recording),
    **{name: entry["value"] for name, entry in calibrated.items()},
}
settings = CavityDiscrepancySettings.from_config(section, cavity, snakemake.params.configfiles)
log.info(
    "0D discrepancy on %.1f beats of %s, %d candidates",
    recording.beats,
    snakemake.input.loop,
    len(settings.candidates or ()),
)
result = analyse_cavity(recording, cavity, law, start, settings)
payload = result.as_dict()
params = {"discrepancy_cavity0d": section, "cavity0d": cavity, "library": snakemake.params.library}
write_discrepancy(
    snakemake.output.json, payload, Meta(params=params, inputs=tuple(snakemake.input))
)
plot_discrepancy_cavity0d(snakemake.output.figure, result)
for entry in payload["ranking"]:
    log.info(
        "candidate %s: score %.4g, held-out RMSE %s",
        entry["name"],
        entry["score"],
        entry.get("heldout_rmse"),
    )
log.info("%s", payload["sentence"])
