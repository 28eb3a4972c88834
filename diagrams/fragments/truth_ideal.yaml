# The ideal plant of the paper's "simulation" sanity rows (`*_ideal` scenarios): rigid joints,
# no friction, exact drive (unit torque constants, no amplifier lag), ideal encoders and F/T
# sensor, the exact model (rigid drives known), no friction estimate, and a 1e-4 s plant step
# (at 5e-4 s the discrete plant's own step leaves ~0.1 mm of lag at 0.17 m/s whatever the
# gains).
identified_model: {exact: true}
drive_estimate: {enabled: false}  # rigid drives, known to the controllers (q̂ = θ̃)
friction_estimate: {enabled: false}
robot:
  plant: {time_step: 0.0001}
  drive:
    elastic: false
    amplifier_bandwidth_hz: 0.0
    torque_constant_gain: [1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0]
  friction: {enabled: false}
  encoders: {ideal: true}
  ft_sensor: {ideal: true}
