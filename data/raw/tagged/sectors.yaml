# Sectors near the mid-ventricle (Zhu 2014 Fig 9), polygons in slice coordinates (mm).
sectors:
  A:
    polygon_mm:
    - - -25.0
      - -40.0
    - - -17.5
      - -40.0
    - - -17.5
      - -30.0
    - - -25.0
      - -30.0
  B:
    polygon_mm:
    - - 17.5
      - -40.0
    - - 25.0
      - -40.0
    - - 25.0
      - -30.0
    - - 17.5
      - -30.0
