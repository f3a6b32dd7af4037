# Snakemake profile for Slurm clusters (snakemake-executor-plugin-slurm):
#   .venv/bin/snakemake --profile profiles/slurm [targets]
# Each job becomes one `sbatch` job. The rules stay cluster-agnostic: their `threads:` become
# --cpus-per-task, `resources: mem_mb` becomes --mem (MB) and `resources: runtime` becomes
# -t (minutes). Any key below can be overridden on the command line (see README.md,
# "Cluster runs (Slurm)").
executor: slurm

# Slurm jobs queued or running at once.
jobs: 100
# Cores requested from Slurm in total across running jobs; rules that ask for
# `threads: workflow.cores` (the FE solves) get this number, capped per job by max-threads.
cores: 256
# CPUs of one job at most: no more than the cores of one compute node.
max-threads: 16

# Outputs written on a compute node can appear late on the submit host's shared filesystem.
latency-wait: 60
rerun-incomplete: true
printshellcmds: true

# For rules that do not give their own resources.
default-resources:
  mem_mb: 2000
  runtime: 60
  # slurm_account: "<your account>"      # if the cluster requires one (else it is guessed)
  # slurm_partition: "<partition>"       # else the cluster's default partition

# The plugin asks `sacct` for job states when it is installed (slurmdbd accounting). On a
# cluster without accounting, use `squeue`, which sees finished jobs for MinJobAge seconds
# (slurm.conf; at least 3 x the first status-check delay, 40 s by default):
# slurm-status-command: squeue
