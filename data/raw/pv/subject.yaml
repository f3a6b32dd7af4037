# Subject of the pressure-volume recording (digital phantom; see data/raw/README.md)
heart_rate_bpm: 75.0
first_beat_s: 0.137
parallel_conductance_m3: 8.0e-06
