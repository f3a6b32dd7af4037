# cardiocal configuration. Every parameter of the workflow lives here; config/schema.yaml
# validates it and documents each key. Units are in the key names.

# Measured data (the shipped folder is a digital phantom written by `cardiocal synth`;
# point this at a real experiment's folder of the same format, see data/raw/README.md).
data_dir: data/raw
results_dir: results

# Phantom cases: raw files relative to data_dir. Adding a case is adding an entry here.
cases:
  A:
    markers: markers/case_A.csv
    drive_pressure_kpa: 137.9
  B:
    markers: markers/case_B.csv
    drive_pressure_kpa: 275.8

# Apex-plane motion from the camera marker tracks (Zhu 2014, section 3, eq. 1, Figs 3-4).
motion:
  cameras: markers/cameras.yaml
  apex_marker: 5
  w_cameras: [side, top]        # cameras whose image shows the long axis (w of marker 5)
  cycle_period_s: 1.0
  grid_step_s: 0.001            # uniform output time grid
  spline:
    smoothing: gcv              # generalized cross-validation (scipy make_smoothing_spline)
    robust_iterations: 6        # iteratively reweighted fits (Tukey bisquare) against outliers
    tukey_c: 4.685              # bisquare tuning constant, in robust standard deviations
    outlier_threshold_sd: 4.0   # points beyond this many robust SDs are flagged as outliers
