# Harmonic-drive stiffness identified by scripts/identify_stiffness.py on the default truth
# (motors braked, links loaded slowly both ways, link angle by an external sensor; slopes fitted
# with the catalogue breakpoints): the controllers' defaults (pa10_drake/model/drive_estimate.py).
drive_estimate:
  enabled: true
  stiffness_k1: [53650.0, 53630.0, 25010.0, 25010.0, 3401.0, 3402.0, 3401.0]
  stiffness_k2: [78120.0, 78160.0, 34010.0, 34010.0, 4702.0, 4701.0, 4703.0]
  stiffness_k3: [97940.0, 97660.0, 44250.0, 43990.0, 5696.0, 5696.0, 5695.0]
  stiffness_t1: [29.0, 29.0, 14.0, 14.0, 2.0, 2.0, 2.0]
  stiffness_t2: [108.0, 108.0, 48.0, 48.0, 6.9, 6.9, 6.9]
