# Overlay for the phantom simulation on the paper-size mesh (Zhu 2014's mesh B: ~85 k 10-node
# tetrahedra; ours ~81 k tetrahedra, ~405 k unknowns). Use it on top of the main config (the
# targets before --configfile, which takes every file name after it):
#
#   .venv/bin/snakemake --cores 2 results/paper/compare/markers_case_A.json \
#       results/paper/compare/markers_case_B.json results/paper/fe/cavity_volumes.png \
#       --configfile config/config.yaml config/presets/paper.yaml
#
# Snakemake merges the two files key by key, this one last. Results go to their own folder, so
# the default-preset results are kept. A case takes several GB and, on the rule's one thread, about
# half an hour; the measured figures are in docs/phantom.md, "Paper preset".
results_dir: results/paper
mesh:
  preset: paper
phantom_fe:
  # The paper's rigid apex bond cannot be solved on this mesh: the rigid rim of the driven disk is
  # a stress singularity that sharpens as the mesh is refined, and elements at the rim invert at
  # t = 0.29-0.32 s (rigid, k = 1000 and k = 500 kPa/mm all fail; k = 200 carries the cycle).
  # k ~ mu_glue / thickness: 200 kPa/mm is, e.g., 1.5 mm of a 300 kPa silicone or 0.2 mm of a
  # 40 kPa gel. On the default mesh it moves the markers by at most 0.37 mm from the rigid bond's.
  apex_attachment_stiffness_kpa_per_mm: 200.0
rule_resources:
  simulate_phantom: {mem_mb: 8000, runtime_min: 90}
