"""Rule plot_phantom: Figs 6-7 (shape), 10 (stress), 11 (volumes), 13-14 (transmural strains)."""

from cardiocal.io.scriptlog import log_to
from cardiocal.mesh import load_phantom_mesh
from cardiocal.phantom.fe_store import PhantomCase
from cardiocal.plots.phantom import plot_shape, plot_stress, plot_transmural, plot_volumes

snakemake = globals()["snakemake"]
log_to(snakemake.log[0])
cases = {
    case: PhantomCase.read(path)
    for case, path in zip(snakemake.params.cases, snakemake.input.fe, strict=True)
}
mesh, _ = load_phantom_mesh(snakemake.input.mesh)
plot_volumes(snakemake.output.volumes, cases)
plot_transmural(snakemake.output.transmural, cases)
plot_shape(snakemake.output.shape, mesh, cases)
first = snakemake.params.cases[0]
plot_stress(snakemake.output.stress, mesh, cases[first], first)
