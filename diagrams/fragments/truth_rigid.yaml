# The rigid truth: the project's default before flexible drives (issue 13), kept so that
# every study can be rerun on it (`scripts/reproduce_paper.py --truth rigid`, or
# `--scenario-text '{inherit: [diagrams/fragments/truth_rigid.yaml]}'`):
# rigid joints (the rotors' inertia on the joints), the LuGre friction at the joints with the
# first round's estimated levels, no load dependence, no warm-up, no amplifier lag, the
# first round's F/T sensor, and the friction estimate identified on this truth; the
# controllers know the drives are rigid (no stiffness estimate: q̂ = θ̃).
drive_estimate: {enabled: false}
robot:
  drive:
    elastic: false
    amplifier_bandwidth_hz: 0.0
  friction:
    coulomb: [8.0, 8.0, 4.0, 4.0, 1.0, 1.0, 1.0]
    static: [11.2, 11.2, 5.6, 5.6, 1.4, 1.4, 1.4]
    stribeck_velocity: [0.02, 0.02, 0.02, 0.02, 0.02, 0.02, 0.02]
    viscous: [10.0, 10.0, 5.0, 5.0, 2.0, 2.0, 2.0]
    bristle_damping: [565.685424949238, 1264.9110640673518, 223.60679774997897, 400.0,
                      21.908902300206645, 25.298221281347036, 15.491933384829668]
    ripple:
      - amplitude: [0.06, 0.06, 0.06, 0.06, 0.06, 0.06, 0.06]
        frequency: 15.915494309189533
        phase: [0.0, 1.1, 2.3, 0.4, 1.7, 2.9, 0.8]
      - amplitude: [0.03, 0.03, 0.03, 0.03, 0.03, 0.03, 0.03]
        frequency: 0.15915494309189535
        phase: [0.5, 2.0, 1.0, 3.0, 0.2, 1.5, 2.5]
    load_coefficient: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
    warmup: {enabled: false}
  ft_sensor:
    period: 0.0005
    bias: [0.03, -0.02, 0.02, 0.001, -0.001, 0.0]
    noise_std: [0.03, 0.03, 0.03, 0.002, 0.002, 0.002]
    resolution: [0.01, 0.01, 0.01, 0.0005, 0.0005, 0.0005]
    cutoff_hz: 300.0
    bias_drift: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
friction_estimate:
  coulomb: [8.114, 7.712, 4.273, 3.764, 1.063, 1.034, 1.059]
  viscous: [10.01, 9.979, 5.0, 5.004, 2.001, 2.001, 2.001]
  sign_width: 0.01
