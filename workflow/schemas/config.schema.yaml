$schema: "https://json-schema.org/draft/2020-12/schema"
description: cardiocal workflow configuration
type: object
additionalProperties: false
properties:
  data_dir:
    type: string
    description: folder of measured data in the formats of data/raw/README.md
    default: data/raw
  results_dir:
    type: string
    default: results
  cases:
    type: object
    description: phantom cases; raw file paths are relative to data_dir
    minProperties: 1
    propertyNames: {pattern: "^[A-Za-z0-9][A-Za-z0-9_-]*$", description: "a case name is a file-name part: letters, digits, _ and -"}
    additionalProperties:
      type: object
      additionalProperties: false
      properties:
        markers:
          type: string
          description: camera marker tracks CSV (time_s, camera, marker, x_px, y_px)
        tagged:
          type: string
          description: long-axis tagged MRI series (HDF5), optional
        drive_pressure_kpa:
          type: number
          exclusiveMinimum: 0
          description: actuator drive pressure (documentation only; the drive is kinematic)
      required: [markers]
  motion:
    type: object
    additionalProperties: false
    properties:
      cameras:
        type: string
        description: camera model YAML, relative to data_dir
        default: markers/cameras.yaml
      apex_marker:
        type: integer
        description: marker on the apex-plane rim used for eq. 1
        default: 5
      w_cameras:
        type: array
        items: {type: string}
        minItems: 1
        description: cameras whose image shows the long axis; their w of the apex marker is pooled
        default: [side]
      cycle_period_s:
        type: number
        exclusiveMinimum: 0
        default: 1.0
      grid_step_s:
        type: number
        exclusiveMinimum: 0
        default: 0.001
      spline:
        type: object
        additionalProperties: false
        properties:
          smoothing:
            enum: [gcv]
            default: gcv
          robust_iterations:
            type: integer
            minimum: 0
            default: 6
          tukey_c:
            type: number
            exclusiveMinimum: 0
            default: 4.685
          outlier_threshold_sd:
            type: number
            exclusiveMinimum: 0
            default: 4.0
        default: {}
    default: {}
  papillary:
    type: object
    description: papillary-muscle recordings, relative to data_dir (format in data/raw/README.md)
    additionalProperties: false
    properties:
      twitches: {type: string, default: papillary/twitches.csv, description: "CSV preload_mn, afterload_mn, time_s, length_mm, force_mn"}
      specimen: {type: string, default: papillary/specimen.yaml, description: "YAML length_mm, radius_mm, temperature_c"}
    required: [twitches, specimen]
  fiber:
    type: object
    description: 1D fibre model (Caruel 2013 section 2.2) and its calibration on the twitches
    additionalProperties: false
    properties:
      elements: {type: integer, minimum: 1, default: 1, description: linear elements along the fibre}
      density_kg_m3: {type: number, minimum: 0, default: 1000.0}
      time_step_s: {type: number, exclusiveMinimum: 0, default: 0.001, description: implicit BDF2 time step}
      law:
        type: object
        description: initial muscle law (passive, series, crossbridge with curve n0, relaxation with curve m0, activation)
        required: [passive, series, crossbridge, relaxation, activation]
      calibration:
        type: object
        additionalProperties: false
        properties:
          activation: {type: array, items: {type: string}, description: free parameters of the activation stage}
          relaxation: {type: array, items: {type: string}, description: free parameters of the relaxation stage}
          joint: {type: array, items: {type: string}, minItems: 1, description: free parameters of the joint refinement}
          probe: {type: array, items: {type: string}, default: [], description: fixed parameters whose identifiability is reported}
          bounds:
            type: object
            additionalProperties: {type: array, items: {type: number}, minItems: 2, maxItems: 2}
          max_iterations: {type: integer, minimum: 1, default: 30}
          max_relative_se: {type: number, exclusiveMinimum: 0, default: 0.5}
          max_abs_correlation: {type: number, exclusiveMinimum: 0, maximum: 1, default: 0.99}
          free_if_warranted: {type: boolean, default: true, description: test each held-fixed parameter from the data and free it if warranted}
          freeing_significance: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1, default: 0.01}
          min_predicted_reduction: {type: number, exclusiveMinimum: 0, maximum: 1, default: 0.25}
          min_excess_reduction: {type: number, exclusiveMinimum: 0, maximum: 1, default: 0.5}
          min_preload_consistency: {type: number, exclusiveMinimum: 0, maximum: 1, default: 0.8}
          free_bounds_factor: {type: number, exclusiveMinimum: 1, default: 10.0}
        required: [activation, relaxation, joint, bounds]
    required: [elements, density_kg_m3, time_step_s, law, calibration]
  discrepancy_fiber:
    type: object
    description: fibre discrepancy stage (issue 9) - candidates, selection, held-out gain
    additionalProperties: false
    properties:
      significance: {type: number, exclusiveMinimum: 0, maximum: 1, default: 0.01, description: LRT significance (Bonferroni over the fitted candidates)}
      fit_top: {type: integer, minimum: 1, default: 2, description: candidates fitted after the score test}
      bootstrap_samples: {type: integer, minimum: 100, default: 2000}
      seed: {type: integer, default: 9}
      max_nfev: {type: integer, minimum: 1, default: 40}
      tolerance: {type: number, exclusiveMinimum: 0, default: 1.0e-6, description: ftol = xtol = gtol of the least-squares fits}
      min_gain_percent: {type: number, minimum: 0, default: 1.0, description: smallest held-out gain for a cause to be named}
      x_scale: {type: string, enum: [jac, typical], default: jac, description: trust-region scaling of the fits}
      extra_starts: {type: integer, minimum: 0, default: 2, description: extra starts of each extension's fit against local minima}
      difference_step: {type: number, exclusiveMinimum: 0, default: 1.0e-6, description: relative forward-difference step of the fits' Jacobians}
      parameter_error: {type: string, enum: [refit, linearised], default: refit, description: "how the fitted parameters' error leaves the held-out sums: refit (exact) or linearised (prediction interval)"}
      folds: {type: integer, minimum: 2, default: 2, description: interleaved afterload groups for held-out prediction}
      heldout_folds:
        type: array
        minItems: 1
        uniqueItems: true
        items: {enum: [afterload, preload]}
        default: [afterload, preload]
        description: fold families pooled for held-out prediction (afterload = interleaved afterload groups at every preload, preload = the afterloaded twitches of one preload from the other's)
      time_step_s: {type: number, exclusiveMinimum: 0, default: 0.001}
      elements: {type: integer, minimum: 1, default: 1}
      density_kg_m3: {type: number, minimum: 0, default: 1000.0}
      reference_strain: {type: number, default: 0.4, description: e_ref of the preload- and length-dependent candidates}
      reclamp_guard_s: {type: number, minimum: 0, maximum: 0.05, default: 0.003, description: 'half-width (s) of the window about the calibrated model''s re-clamp of each afterloaded twitch whose force samples carry no weight (the lever''s impact: a force step at a time the 1 kHz samples cannot resolve); 0 keeps every sample'}
      base_parameters:
        type: object
        minProperties: 1
        description: calibrated parameters refitted with every candidate, name -> [lower, upper]
        additionalProperties: {type: array, items: {type: number}, minItems: 2, maxItems: 2}
      candidate_bounds:
        type: object
        description: candidate name -> [lower, upper] of its parameter (must contain 0)
        additionalProperties: {type: array, items: {type: number}, minItems: 2, maxItems: 2}
      candidates: {type: array, items: {type: string}, description: "the candidate extensions analysed (names of the family's registry; unknown names and an empty list are errors)"}
      noise_tolerance: {type: number, minimum: 0, default: 0.1, description: "held-out misfit within the noise up to (1 + noise_tolerance) noise SDs RMS"}
      misfit_alpha: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1, default: 0.05, description: level of the held-out misfit test}
      min_explained_fraction: {type: number, exclusiveMinimum: 0, maximum: 1, default: 0.5, description: "share of the baseline's excess held-out misfit a candidate must explain to be named"}
      discovery:
        type: object
        description: sparse additive correction of an unexplained or partial misfit (lasso path, held-out sparsity, series bootstrap)
        additionalProperties: false
        properties:
          penalties: {type: integer, minimum: 2, default: 40}
          bootstrap_samples: {type: integer, minimum: 10, default: 200}
        default: {penalties: 40, bootstrap_samples: 200}
    required: [significance, fit_top, bootstrap_samples, seed, time_step_s, base_parameters, candidates, noise_tolerance, misfit_alpha, min_explained_fraction, discovery]
  discrepancy_cavity0d:
    type: object
    description: 0D discrepancy stage (issue 21) - candidates, selection, held-out gain on the PV recording
    additionalProperties: false
    properties:
      significance: {type: number, exclusiveMinimum: 0, maximum: 1, default: 0.01}
      fit_top: {type: integer, minimum: 1, default: 3}
      bootstrap_samples: {type: integer, minimum: 100, default: 2000}
      seed: {type: integer, default: 9}
      max_nfev: {type: integer, minimum: 1, default: 30}
      tolerance: {type: number, exclusiveMinimum: 0, default: 1.0e-6}
      min_gain_percent: {type: number, minimum: 0, default: 1.0}
      candidates: {type: array, minItems: 1, uniqueItems: true, items: {enum: [pericardial_restraint, mitral_regurgitation, viscous_wall]}}
      noise_tolerance: {type: number, minimum: 0, default: 0.1}
      misfit_alpha: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1, default: 0.05}
      min_explained_fraction: {type: number, exclusiveMinimum: 0, maximum: 1, default: 0.5}
      discovery:
        type: object
        additionalProperties: false
        properties:
          penalties: {type: integer, minimum: 2, default: 40}
          bootstrap_samples: {type: integer, minimum: 10, default: 200}
        default: {penalties: 40, bootstrap_samples: 200}
      x_scale: {type: string, enum: [jac, typical], default: jac}
      extra_starts: {type: integer, minimum: 0, default: 0}
      start_backtracking: {type: integer, minimum: 0, default: 8, description: halvings of an extension's one-step start towards 0 while it fits worse than the baseline}
      difference_step: {type: number, exclusiveMinimum: 0, default: 1.0e-4}
      parameter_error: {type: string, enum: [refit, linearised], default: refit}
      folds: {type: integer, minimum: 2, default: 2, description: interleaved beats for held-out prediction}
      witness_windows: {type: integer, minimum: 3, default: 8, description: windows of the cycle taken as independent witnesses of model error}
      free_volume_shift_bounds: {type: array, items: {type: number}, minItems: 2, maxItems: 2, default: [-0.4, 0.4], description: "[lower, upper] of the pericardial restraint's free volume as a shift of cavity0d.pericardial_restraint.free_volume_m3"}
      steady_tolerance: {type: number, exclusiveMinimum: 0, maximum: 1.0e-4, default: 1.0e-6, description: relative change over a beat that ends every run}
      max_cycles: {type: integer, minimum: 1, default: 150}
      base_parameters: {type: array, minItems: 1, uniqueItems: true, items: {type: string}, description: names of cavity0d.calibration refitted with every candidate}
      candidate_bounds:
        type: object
        additionalProperties: false
        properties:
          pericardial_restraint: {type: array, items: {type: number}, minItems: 2, maxItems: 2}
          mitral_regurgitation: {type: array, items: {type: number}, minItems: 2, maxItems: 2}
          viscous_wall: {type: array, items: {type: number}, minItems: 2, maxItems: 2}
    required: [significance, fit_top, bootstrap_samples, seed, max_nfev, tolerance, min_gain_percent, candidates, noise_tolerance, misfit_alpha, min_explained_fraction, discovery, x_scale, extra_starts, start_backtracking, difference_step, parameter_error, folds, witness_windows, free_volume_shift_bounds, steady_tolerance, max_cycles, base_parameters]
  cavity0d:
    type: object
    description: 0D ventricle (Caruel 2013 section 2.1, Fig 4)
    additionalProperties: false
    properties:
      sets: {type: array, items: {enum: [paper, calibrated]}, minItems: 1, default: [paper, calibrated]}
      period_s: {type: number, exclusiveMinimum: 0, default: 0.8}
      time_step_s: {type: number, exclusiveMinimum: 0, default: 0.002}
      max_cycles: {type: integer, minimum: 1, default: 40}
      steady_tolerance: {type: number, exclusiveMinimum: 0, default: 1.0e-4}
      initial_arterial_pressure_pa: {type: number, exclusiveMinimum: 0, default: 1.0e+4}
      sigma0_pa: {type: number, exclusiveMinimum: 0, default: 1.1e+5}
      geometry:
        type: object
        additionalProperties: false
        properties:
          radius_m: {type: number, exclusiveMinimum: 0}
          thickness_m: {type: number, exclusiveMinimum: 0}
          density_kg_m3: {type: number, minimum: 0}
        required: [radius_m, thickness_m, density_kg_m3]
      valves:
        type: object
        additionalProperties: false
        properties:
          aortic_resistance_pa_s_m3: {type: number, exclusiveMinimum: 0}
          mitral_resistance_pa_s_m3: {type: number, exclusiveMinimum: 0}
          mitral_regurgitant_conductance_m3_per_pa_s: {type: number, minimum: 0, default: 0.0, description: back-flow of the closed mitral valve per Pa of Pv - Pat (0 - a competent valve)}
        required: [aortic_resistance_pa_s_m3, mitral_resistance_pa_s_m3]
      circulation:
        type: object
        additionalProperties: false
        properties:
          Cp_m3_per_pa: {type: number, exclusiveMinimum: 0}
          Rp_pa_s_m3: {type: number, exclusiveMinimum: 0}
          Cd_m3_per_pa: {type: number, exclusiveMinimum: 0}
          Rd_pa_s_m3: {type: number, exclusiveMinimum: 0}
          Pvs_pa: {type: number}
        required: [Cp_m3_per_pa, Rp_pa_s_m3, Cd_m3_per_pa, Rd_pa_s_m3, Pvs_pa]
      atrial_pressure:
        type: object
        additionalProperties: false
        properties:
          time_s: {type: array, items: {type: number}, minItems: 2}
          pressure_pa: {type: array, items: {type: number}, minItems: 2}
        required: [time_s, pressure_pa]
      pericardial_restraint:
        type: object
        description: a pericardial sac on the wall (cardiocal.reduced.cavity0d.PericardialRestraint)
        additionalProperties: false
        properties:
          stiffness_pa: {type: number, minimum: 0, default: 0.0}
          free_volume_m3: {type: number, exclusiveMinimum: 0, default: 1.2e-4}
        required: [stiffness_pa, free_volume_m3]
      calibration:
        type: object
        description: the 0D model's calibration on the measured pressure-volume loop (cardiocal.calibrate.cavity)
        additionalProperties: false
        properties:
          free: {type: array, items: {type: string}, minItems: 1}
          bounds:
            type: object
            additionalProperties: {type: array, items: {type: number}, minItems: 2, maxItems: 2}
          max_iterations: {type: integer, minimum: 1, default: 30}
          max_relative_se: {type: number, exclusiveMinimum: 0, default: 0.5}
          max_abs_correlation: {type: number, exclusiveMinimum: 0, maximum: 1, default: 0.99}
        required: [free, bounds, max_iterations, max_relative_se, max_abs_correlation]
    required: [sets, period_s, time_step_s, max_cycles, steady_tolerance, initial_arterial_pressure_pa, sigma0_pa, geometry, valves, circulation, atrial_pressure, calibration]
  pv:
    type: object
    description: conductance-catheter pressure-volume recording, relative to data_dir (data/raw/README.md)
    additionalProperties: false
    properties:
      loop: {type: string, default: pv/loop.csv}
      subject: {type: string, default: pv/subject.yaml}
    required: [loop, subject]
  mri:
    type: object
    description: short-axis MRI stack (NIfTI or any 3D format SimpleITK reads), relative to data_dir
    additionalProperties: false
    properties:
      stack: {type: string, default: mri/short_axis.nii.gz}
    required: [stack]
  mesh:
    type: object
    description: segmentation of the MRI stack and its tagged 10-node tetrahedral mesh, or an imported mesh
    additionalProperties: false
    properties:
      source: {enum: [segmentation, file], default: segmentation}
      preset: {type: string, default: default}
      segmentation:
        type: object
        properties:
          gaussian_sigma_mm:
            type: array
            items: {type: number, minimum: 0}
            minItems: 3
            maxItems: 3
            default: [0.7, 0.7, 0.0]
          bias_correction: {type: boolean, default: true}
          bias_shrink_factor: {type: integer, minimum: 1, default: 2}
          bias_iterations:
            type: array
            items: {type: integer, minimum: 1}
            minItems: 1
            default: [30, 30, 20]
          threshold:
            oneOf:
              - {enum: [half_maximum, otsu]}
              - {type: number}
            default: half_maximum
          opening_radius_px: {type: integer, minimum: 0, default: 1}
          isolated_max_fraction: {type: number, exclusiveMinimum: 0, maximum: 1, default: 0.05}
          expected_cavities: {type: integer, minimum: 0, default: 2}
        additionalProperties: false
        default: {}
      surface:
        type: object
        properties:
          surface_sigma_mm: {type: number, minimum: 0, default: 0.0}
          feature_angle_deg: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 180, default: 60.0}
          max_volume_change: {type: number, exclusiveMinimum: 0, default: 0.005}
          min_jacobian_ratio: {type: number, minimum: 0, exclusiveMaximum: 1, default: 0.2}
        additionalProperties: false
        default: {}
      presets:
        type: object
        minProperties: 1
        additionalProperties:
          type: object
          properties:
            element_size_mm: {type: number, exclusiveMinimum: 0}
            surface_grid_mm: {type: number, exclusiveMinimum: 0}
          required: [element_size_mm, surface_grid_mm]
          additionalProperties: false
      import:
        type: object
        additionalProperties: false
        properties:
          path: {type: [string, "null"], default: null}
          tags:
            type: object
            additionalProperties: {type: string}
            default: {}
        default: {}
    required: [presets]
  rule_resources:
    type: object
    description: memory (MB) and run-time limit (min) that the rules whose needs grow with the mesh declare
    required: [build_mesh, simulate_phantom, compare_markers, plot_phantom]
    additionalProperties:
      type: object
      required: [mem_mb, runtime_min]
      properties:
        mem_mb: {type: integer, minimum: 100}
        runtime_min: {type: integer, minimum: 1}
      additionalProperties: false
  phantom_fe:
    type: object
    description: phantom simulation of each case (Zhu 2014, sections 4.2.3-5.3)
    required: [shear_modulus_kpa, time_step_s, markers, cavities, paths, path_points, solver]
    additionalProperties: false
    properties:
      shear_modulus_kpa: {type: number, exclusiveMinimum: 0, default: 36.75}
      time_step_s: {type: number, exclusiveMinimum: 0, maximum: 0.5, default: 0.02}
      base_stiffness_kpa_per_mm: {type: [number, "null"], exclusiveMinimum: 0, default: null}
      apex_attachment_stiffness_kpa_per_mm:
        type: [number, "null"]
        exclusiveMinimum: 0
        default: null
        description: "compliant apex bond, traction k (g - u) per reference area (kPa/mm); null: rigid (eq. 1 prescribed)"
      markers:
        type: object
        required: [ids, camera, depth_axis, depth_mm, surface]
        additionalProperties: false
        properties:
          ids: {type: array, items: {type: integer, minimum: 1}, minItems: 1}
          camera: {type: string}
          depth_axis: {enum: ["+x", "-x", "+y", "-y", "+z", "-z"]}
          depth_mm: {type: number, minimum: 0}
          surface: {type: string}
      cavities: {type: object, additionalProperties: {type: string}}
      paths:
        type: object
        additionalProperties:
          type: object
          required: [z_mm, direction]
          additionalProperties: false
          properties:
            z_mm: {type: number}
            direction: {type: array, items: {type: number}, minItems: 3, maxItems: 3}
      path_points: {type: integer, minimum: 2, default: 21}
      solver:
        type: object
        additionalProperties: false
        required: [relative_tolerance, absolute_tolerance, linear_solver]
        properties:
          relative_tolerance: {type: number, exclusiveMinimum: 0}
          absolute_tolerance: {type: number, exclusiveMinimum: 0}
          linear_solver: {enum: [pardiso, scipy]}
          reuse_factorisation: {type: boolean}
          reuse_from_dofs: {type: integer, minimum: 0}
          extrapolation_order: {enum: [0, 1, 2], description: "initial guess of a load step: the last states' polynomial of this order in the load"}
          krylov:
            type: object
            additionalProperties: false
            required: [relative_tolerance, increment_relative_tolerance, max_iterations, refresh_after_iterations]
            properties:
              relative_tolerance: {type: number, exclusiveMinimum: 0}
              increment_relative_tolerance: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1, description: "GMRES tolerance of a step's first Newton iteration (the Dirichlet increment)"}
              max_iterations: {type: integer, minimum: 1}
              refresh_after_iterations: {type: integer, minimum: 1}
  discrepancy_phantom:
    type: object
    description: discrepancy analysis of the phantom markers (issue 9)
    required: [sweep, time_step_s, fe_runs, significance, fit_top, bootstrap_samples, seed, min_gain_percent, candidates, noise_tolerance, misfit_alpha, min_explained_fraction, discovery]
    additionalProperties: false
    properties:
      sweep: {type: string, description: "Paramspace TSV (columns candidate, value) of the sweep figure on request"}
      time_step_s: {type: number, exclusiveMinimum: 0, maximum: 0.5, description: "quasi-static step of the FE runs of the candidates, s"}
      fe_runs:
        type: object
        description: "Gauss-Newton on the FE model: when an FE candidate is solved again at its estimate"
        required: [tolerance_se, max_runs]
        additionalProperties: false
        properties:
          tolerance_se: {type: number, exclusiveMinimum: 0, description: "an estimate within this many standard errors of a run needs no new run"}
          max_runs: {type: integer, minimum: 1, description: "most FE runs of a candidate beyond the baseline"}
      significance: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1}
      fit_top: {type: integer, minimum: 1}
      bootstrap_samples: {type: integer, minimum: 100}
      seed: {type: integer}
      min_gain_percent: {type: number, minimum: 0}
      candidates: {type: array, items: {type: string}, description: "the candidate extensions analysed (names of the family's registry; unknown names and an empty list are errors)"}
      noise_tolerance: {type: number, minimum: 0, default: 0.1, description: "held-out misfit within the noise up to (1 + noise_tolerance) noise SDs RMS"}
      misfit_alpha: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1, default: 0.05, description: level of the held-out misfit test}
      min_explained_fraction: {type: number, exclusiveMinimum: 0, maximum: 1, default: 0.5, description: "share of the baseline's excess held-out misfit a candidate must explain to be named"}
      parameter_error: {type: string, enum: [refit, linearised], default: refit, description: "how the fitted parameters' error leaves the held-out sums: refit (exact) or linearised (prediction interval)"}
      discovery:
        type: object
        description: sparse additive correction of an unexplained or partial misfit (lasso path, held-out sparsity, series bootstrap)
        additionalProperties: false
        properties:
          penalties: {type: integer, minimum: 2, default: 40}
          bootstrap_samples: {type: integer, minimum: 10, default: 200}
        default: {penalties: 40, bootstrap_samples: 200}
      strain_witness:
        type: object
        description: "the tagged-MRI sector strains fitted beside the markers (cases with a tagged series); no components: markers only"
        required: [components, last_frame_s]
        additionalProperties: false
        properties:
          components: {type: array, uniqueItems: true, items: {type: string, enum: [Err, Ezz, Erz]}, description: "the sector strain components fitted"}
          last_frame_s: {type: number, exclusiveMinimum: 0, description: "the last tagged frame time kept, s (the tags fade with T1)"}
        default: {components: [], last_frame_s: 0.95}
      mesh_error:
        type: object
        description: "the stage mesh's own error in every series, from a baseline on a finer mesh of the segmentation (Richardson's extrapolation)"
        required: [refine, refinement, order]
        additionalProperties: false
        properties:
          refine: {type: boolean, description: "false: no finer mesh; the series' noise and the witness sandwich alone (needs mesh.source segmentation)"}
          refinement: {type: number, exclusiveMinimum: 1, description: "the finer mesh's element size is the preset's divided by this"}
          order: {type: number, exclusiveMinimum: 0, description: "the order p at which markers and strains converge, error ~ h^p"}
        default: {refine: false, refinement: 1.5, order: 2.0}
      geometry_error:
        type: object
        description: "the segmented geometry's own error in every series: the baseline on the stage mesh scaled about the long axis"
        required: [radial_scale]
        additionalProperties: false
        properties:
          radial_scale: {type: number, minimum: 0, maximum: 0.5, description: "relative radial scale of the moved geometry (0: no geometry error)"}
        default: {radial_scale: 0.0}
  strain:
    type: object
    required: [sectors, bsdir, registration_error]
    additionalProperties: false
    properties:
      sectors: {type: string}
      registration_error:
        type: object
        required: [estimate, tag_spacing_mm, t1_s, supersample, draws, seed]
        additionalProperties: false
        properties:
          estimate: {type: boolean}
          tag_spacing_mm: {type: number, exclusiveMinimum: 0}
          t1_s: {type: number, exclusiveMinimum: 0}
          supersample: {type: integer, minimum: 1}
          draws: {type: integer, minimum: 1}
          seed: {type: integer, minimum: 0}
      bsdir:
        type: object
        required: [grid_spacing_mm, metric, iterations, convergence_minimum, gradient_tolerance, threads, shrink_factors, smoothing_sigmas_mm, interpolator, histogram_bins, optimizer, grid_shifts, fading]
        additionalProperties: false
        properties:
          grid_spacing_mm:            # one spacing, or [along c1, along c2] of the slice
            oneOf:
              - {type: number, exclusiveMinimum: 0}
              - {type: array, items: {type: number, exclusiveMinimum: 0}, minItems: 2, maxItems: 2}
          metric: {enum: [correlation, mean_squares, mattes]}
          interpolator: {enum: [linear, bspline]}
          optimizer: {enum: [gradient_descent, lbfgsb]}
          histogram_bins: {type: integer, minimum: 4}
          iterations: {type: integer, minimum: 1, description: "optimizer iterations per pyramid level, at most"}
          convergence_minimum: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1, description: "gradient descent: the normalised metric's slope over 10 iterations below which a level stops"}
          gradient_tolerance: {type: number, exclusiveMinimum: 0, description: "lbfgsb: projected-gradient tolerance"}
          threads: {type: integer, minimum: 1, description: "the metric's threads (1: sums in a fixed order, reproducible)"}
          shrink_factors: {type: array, items: {type: integer, minimum: 1}}
          smoothing_sigmas_mm: {type: array, items: {type: number, minimum: 0}}
          fading: {enum: [none, last_frame], description: "last_frame: frame k is registered to frame 0 faded like frame k, from the last frame (cardiocal.imaging.registration)"}
          grid_shifts: {type: array, minItems: 1, uniqueItems: true, items: {type: number, minimum: 0, exclusiveMaximum: 1}, description: "control-grid placements, fractions of its spacing along both image axes; the registrations' displacements are averaged"}
required: [strain, phantom_fe, rule_resources, discrepancy_phantom, data_dir, results_dir, cases, motion, papillary, fiber, discrepancy_fiber, discrepancy_cavity0d, cavity0d, pv, mri, mesh]
