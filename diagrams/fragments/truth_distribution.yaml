# The project's truth distribution: what a PA10 like the paper's may be, for the Monte-Carlo
# (diagrams/sweeps/montecarlo.yaml) and the tuning (diagrams/tuning/tune.yaml), which inherit
# these fields (`random.inherit` / `truths.inherit`, docs/sweeps.md) with their own seeds.
# Chosen in issue 26 from the consistency map (docs/reproduction.md, "The truth against the
# real arm"; diagrams/sweeps/paper_consistency.yaml); every range with its source or reason
# (docs/truth.md, "The truth distribution"). Where the controllers' own identified estimate
# of a parameter exists, it follows the arm (`also`): a lab identifies the arm it has, and the
# project's virtual identifications come within 1 % (stiffness) and 2 % (breakaway) of the
# truth they run on (scripts/identify_stiffness.py, scripts/identify_friction.py).
fields:
  # Harmonic-drive stiffness, per joint, all three segments: × 0.4–1.0 of the catalogue's
  # gear-only values (Harmonic Drive CHA §3.3.5), an upper bound for a joint that adds its
  # output bearing, housing and link; the baseline observations hold over the whole swept
  # range, so no value inside it is preferred (uniform).
  - {field: robot.drive.stiffness_k1, distribution: scale_uniform, low: 0.4, high: 1.0,
     also: [robot.drive.stiffness_k2, robot.drive.stiffness_k3, drive_estimate.stiffness_k1,
            drive_estimate.stiffness_k2, drive_estimate.stiffness_k3]}
  # Friction level, per joint: × 0.7–2 of the CHA no-load analogues (no PA10 identification
  # is public; a PA10 joint adds seals and bearings to the bare gear), the whole curve
  # (Coulomb, breakaway, viscous) and the identified estimate with it (identified on that
  # arm, cold, at one pose); log-uniform: a factor, not an offset.
  - {field: robot.friction.coulomb, distribution: scale_loguniform, low: 0.7, high: 2.0,
     also: [robot.friction.static, robot.friction.viscous, friction_estimate.coulomb,
            friction_estimate.viscous]}
  # The friction's drift phase: 0–2 h after power-on, cold to warm (the estimate stays cold).
  - {field: robot.friction.warmup.time_since_power_on, distribution: uniform, low: 0.0,
     high: 7200.0}
  # Load dependence 0.05–0.25 (docs/truth.md: HD efficiency data; the estimate carries the
  # default's load at its identification pose).
  - {field: robot.friction.load_coefficient, distribution: uniform, low: 0.05, high: 0.25,
     per_entry: false}
  # Identified-model link masses ±8 % (on top of its default errors), per link.
  - {field: identified_model.mass_scale, distribution: scale_uniform, low: 0.92, high: 1.08}
  # The wall of the force experiments, 2e4–2e5 N/m (docs/truth.md; pa10_parameters.md).
  - {field: robot.wall.stiffness, distribution: loguniform, low: 2.0e4, high: 2.0e5}
  # F/T force offsets left after the tare, σ 0.03 N per axis (JR3-class).
  - {field: "robot.ft_sensor.bias[0]", distribution: normal, mean: 0.0, std: 0.03}
  - {field: "robot.ft_sensor.bias[1]", distribution: normal, mean: 0.0, std: 0.03}
  - {field: "robot.ft_sensor.bias[2]", distribution: normal, mean: 0.0, std: 0.03}
