# The verdict's Monte-Carlo (issue 15, docs/reproduction.md): both OSCs at their tuned gains
# (diagrams/fragments/tuned_gains.yaml, through the scenario files) on 32 sampled truths —
# drawn like the tuning's (diagrams/tuning/tune.yaml) but with another seed, so no truth the
# gains were tuned on is in the test — on Fig 4 (the 0.2 m line) and Fig 7 at 1 N and 10 N.
# Every sample runs all six scenarios with the same values (paired): the report gives, per
# metric, each controller's distribution and the share of truths in which one beats the other.
#   python scripts/sweep.py diagrams/sweeps/montecarlo.yaml --out results/sweeps/montecarlo
scenario_file: diagrams/fig7_force.yaml
scenarios: [conventional_1N, multirate_1N, conventional_10N, multirate_10N,
            fig4_line.yaml#conventional, fig4_line.yaml#multirate]
compare:
  - [conventional_1N, multirate_1N]
  - [conventional_10N, multirate_10N]
  - [fig4_line.yaml#conventional, fig4_line.yaml#multirate]
random:
  samples: 32
  seed: 11
  fields:
    - {field: identified_model.mass_scale, distribution: scale_uniform, low: 0.92, high: 1.08}
    - {field: robot.friction.coulomb, distribution: scale_uniform, low: 0.7, high: 1.3,
       also: [robot.friction.static]}
    - {field: robot.friction.warmup.time_since_power_on, distribution: uniform, low: 0.0,
       high: 7200.0}
    - {field: robot.friction.load_coefficient, distribution: uniform, low: 0.05, high: 0.25,
       per_entry: false}
    - {field: robot.drive.stiffness_k1, distribution: scale_uniform, low: 0.75, high: 1.25,
       also: [robot.drive.stiffness_k2, robot.drive.stiffness_k3]}
    - {field: robot.wall.stiffness, distribution: loguniform, low: 2.0e4, high: 2.0e5}
    - {field: "robot.ft_sensor.bias[0]", distribution: normal, mean: 0.0, std: 0.03}
    - {field: "robot.ft_sensor.bias[1]", distribution: normal, mean: 0.0, std: 0.03}
    - {field: "robot.ft_sensor.bias[2]", distribution: normal, mean: 0.0, std: 0.03}
metrics: [force_error_N.std, force_error_N.peak_to_peak, force_error_N.contact_loss_fraction,
          position_error_mm.rms, position_error_mm.max, position_error_encoder_mm.rms,
          torque.worst.rate_rms, torque.worst.saturated_fraction]
