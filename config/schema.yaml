$schema: "https://json-schema.org/draft/2020-12/schema"
description: cardiocal workflow configuration
type: object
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
    additionalProperties:
      type: object
      properties:
        markers:
          type: string
          description: camera marker tracks CSV (time_s, camera, marker, x_px, y_px)
        drive_pressure_kpa:
          type: number
          exclusiveMinimum: 0
          description: actuator drive pressure (documentation only; the drive is kinematic)
      required: [markers]
  motion:
    type: object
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
        default: [side, top]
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
required: [data_dir, results_dir, cases, motion]
