# Papillary-muscle specimen (digital phantom; see data/raw/README.md)
length_mm: 5.0
radius_mm: 1.3
temperature_c: 25.0
