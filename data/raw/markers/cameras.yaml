# Camera calibration of the marker-tracking rig (format: data/raw/README.md).
cameras:
  apex:
    scale_mm_per_px: 0.2
    origin_px:
    - 320.0
    - 240.0
    image_x_axis: +x
    image_y_axis: -y
  side:
    scale_mm_per_px: 0.2
    origin_px:
    - 40.0
    - 240.0
    image_x_axis: -z
    image_y_axis: -x
  top:
    scale_mm_per_px: 0.2
    origin_px:
    - 40.0
    - 240.0
    image_x_axis: -z
    image_y_axis: -y
apex_plane:
  centre_mm:
  - 0.0
  - 0.0
  - -70.0
  radius_mm: 12.0
