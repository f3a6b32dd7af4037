"""Rule simulate_cavity0d: the periodic PV loop of the 0D ventricle for one parameter set (Caruel
2013, Fig 4)."""

from cardiocal.calibrate.fiber_store import read_calibrated_law
from cardiocal.io import Meta
from cardiocal.io.scriptlog import log_to
from cardiocal.muscle.config import law_from_config
from cardiocal.reduced.cavity0d import run_cavity
from cardiocal.reduced.cavity_store import CavityRecord

snakemake = globals()["snakemake"]
log = log_to(snakemake.log[0])
if snakemake.wildcards.set == "calibrated":
    source = snakemake.input.calibration
    law = read_calibrated_law(source)
    inputs = (source,)
else:
    law = law_from_config(snakemake.params.paper_law, snakemake.params.configfiles, "fiber.law")
    inputs = ()
section = dict(snakemake.params.cavity0d)
result = run_cavity(section, law, snakemake.params.configfiles)
meta = Meta(
    params={
        "cavity0d": section,
        "paper_law": snakemake.params.paper_law,
        "set": snakemake.wildcards.set,
        "library": snakemake.params.library,
    },
    inputs=inputs,
)
record = CavityRecord.of(result)
record.write(snakemake.output.h5, snakemake.output.json, meta)
log.info("set %s: %s", snakemake.wildcards.set, record.metrics)
