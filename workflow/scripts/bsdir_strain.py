"""Rule bsdir_strain: register the tagged series, sector strains, compare with the FE (Fig 9)."""

from cardiocal.imaging.bsdir import (
    bsdir_strain,
    compare_sector_strains,
    fe_sector_strain,
    sector_reference_points,
)
from cardiocal.imaging.registration import BsdirSettings
from cardiocal.imaging.registration_error import RegistrationErrorSettings, registration_error
from cardiocal.imaging.strain_store import SectorStrains, write_strain_comparison
from cardiocal.imaging.tagged_io import read_sectors, read_tagged_series
from cardiocal.io import Meta
from cardiocal.io.scriptlog import log_to
from cardiocal.mesh import load_phantom_mesh
from cardiocal.phantom.fe_store import PhantomCase
from cardiocal.plots.strain import plot_sector_strains

snakemake = globals()["snakemake"]
log = log_to(snakemake.log[0])
p = snakemake.params.bsdir
settings = BsdirSettings.from_config(p)
series = read_tagged_series(snakemake.input.tagged)
sectors = read_sectors(snakemake.input.sectors, series.grid)
# the FE side first: frame times outside the simulated cycle or a sector outside the mesh are
# refused before minutes of registration
mesh, _ = load_phantom_mesh(snakemake.input.mesh)
states = PhantomCase.read(snakemake.input.fe, states=True).states
solution = states.solution(mesh, snakemake.params.shear_modulus_kpa, snakemake.input.fe)
fe = fe_sector_strain(solution, series, sectors, snakemake.input.sectors)
result = bsdir_strain(series, sectors, settings)
error_settings = RegistrationErrorSettings.from_config(snakemake.params.registration_error)
error = None
if error_settings.estimate:
    error = registration_error(
        solution,
        series,
        sectors,
        settings,
        error_settings,
        snakemake.input.sectors,
        progress=lambda k: log.info(
            "the registration's error: the FE motion imaged like the series, draw %d of %d",
            k + 1,
            error_settings.draws,
        ),
        fe=fe,
    )
comparison = compare_sector_strains(result.sector_strain, fe)
params = {
    "bsdir": p,
    "registration_error": snakemake.params.registration_error,
    "library": snakemake.params.library,
}
meta = Meta(params=params, inputs=tuple(snakemake.input))
points = {name: sector_reference_points(series, mask) for name, mask in sectors.items()}
SectorStrains(result.time_s, result.sector_strain, fe, points, result.displacement_mm, error).write(
    snakemake.output.h5, meta
)
write_strain_comparison(snakemake.output.json, comparison, meta)
plot_sector_strains(
    snakemake.output.figure,
    result.time_s,
    result.sector_strain,
    fe,
    snakemake.wildcards.case,
    comparison,
)
log.info("%s", comparison)
