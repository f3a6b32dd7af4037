"""Rule bsdir_strain: register the tagged series, sector strains, compare with the FE (Fig 9)."""

from cardiocal.imaging.bsdir import bsdir_strain, compare_sector_strains, fe_sector_strain
from cardiocal.imaging.registration import BsdirSettings
from cardiocal.imaging.tagged_io import read_sectors, read_tagged_series
from cardiocal.io import Meta, atomic_hdf5, put_dataset, write_json
from cardiocal.io.scriptlog import log_to
from cardiocal.mesh import load_phantom_mesh
from cardiocal.phantom.results import read_solution
from cardiocal.plots.strain import plot_sector_strains

snakemake = globals()["snakemake"]
log = log_to(snakemake.log[0])
p = snakemake.params.bsdir
settings = BsdirSettings.from_config(p)
series = read_tagged_series(snakemake.input.tagged)
sectors = read_sectors(snakemake.input.sectors, series.grid)
result = bsdir_strain(series, sectors, settings)
mesh, _ = load_phantom_mesh(snakemake.input.mesh)
fe = fe_sector_strain(read_solution(mesh, snakemake.input.fe, snakemake.params.shear_modulus_kpa), series, sectors, snakemake.input.sectors)
comparison = compare_sector_strains(result.sector_strain, fe)
params = {"bsdir": p, "library": snakemake.params.library}
meta = Meta(params=params, inputs=tuple(snakemake.input))
with atomic_hdf5(snakemake.output.h5, meta) as handle:
    put_dataset(handle, "time_s", result.time_s, "s")
    handle.create_dataset("displacement_mm", data=result.displacement_mm.astype("float32"), compression="gzip").attrs["units"] = "mm"
    for sector, components in result.sector_strain.items():
        for component, values in components.items():
            put_dataset(handle, f"bsdir/{sector}/{component}", values, "1")
            put_dataset(handle, f"fe/{sector}/{component}", fe[sector][component], "1")
write_json(snakemake.output.json, comparison, meta)
plot_sector_strains(snakemake.output.figure, result.time_s, result.sector_strain, fe, snakemake.wildcards.case, comparison)
log.info("%s", comparison)
