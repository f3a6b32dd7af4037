# A cheap configuration of the whole workflow for the slow workflow tests (tests/workflow/):
# passed with `--configfile` over config/config.yaml, whose keys it overrides. The default mesh,
# fewer quasi-static steps, a three-point sweep, short fits and few bootstrap resamples.
phantom_fe:
  time_step_s: 0.05
discrepancy_phantom:
  sweep: tests/workflow/cheap_sweep.tsv
  time_step_s: 0.1
  fit_top: 2
  bootstrap_samples: 100
fiber:
  calibration:
    max_iterations: 4
discrepancy_fiber:
  fit_top: 1
  max_nfev: 3
  extra_starts: 0
  bootstrap_samples: 100
strain:
  bsdir:
    iterations: 20
    shrink_factors: [1]
    smoothing_sigmas_mm: [0.0]
    grid_shifts: [0.0]
