# One robust tuning procedure for both OSCs (scripts/tune.py, docs/tuning.md): each searches
# its own gains with the same budget, judged on the same 8 sampled truths by the same
# objective (Fig 4 RMS at the true tool tip over 0.1 mm + Fig 7 1 N force std over 0.05 N,
# 90th percentile over the truths) and the same constraints, by an Optuna study each.
#   python scripts/tune.py diagrams/tuning/tune.yaml --out results/tuning --write-fragment
#   python scripts/tune.py diagrams/tuning/tune.yaml --pareto --out results/pareto --write-docs
truths:
  # 8: what the shipped studies ran (issue 27; a trial is 16 runs, ~30–35 s on 2 workers).
  # The Monte-Carlo's 32 other truths test the choice (docs/reproduction.md); 16 here doubles
  # every trial's cost
  samples: 8
  seed: 7  # the Monte-Carlo's truths are seed 11
  # the project's truth distribution (docs/truth.md, issue 26)
  inherit: [../fragments/truth_distribution.yaml]
objective:
  position_metric: position_error_mm.rms
  position_scale: 0.1  # [mm]
  force_metric: force_error_N.std
  force_scale: 0.05  # [N]
  percentile: 90.0
  # --pareto: the shipped point is the front's lowest Fig 4 p90 with Fig 7 p90 ≤ 0.05 N (the
  # issue's 1 N target); the hypervolume (the stopping rule) is measured up to 1 mm, 0.2 N
  pareto_force_bound: 0.05
  pareto_reference: [1.0, 0.2]
constraints:
  max_saturated_fraction: 0.01
  # [N·m/s] the worst joint's torque-rate RMS (declared: a limit-to-limit reversal of the
  # shoulder's 158 N·m thirty times a second; the chattering runs of issue 15 reach 40 kN·m/s)
  max_torque_rate_rms: 1.0e4
search:
  # the trial budget per controller (complete + pruned), the same for both; each trial runs
  # its truths one at a time and the pruner stops the hopeless ones (docs/tuning.md)
  # (240: the shipped fronts; both stopped by the rule before it, at 84 and 168 own trials)
  candidates: 240
  batch: 4  # trials per round, their truths in parallel on the Dask workers
  sampler: tpe  # with the constraints (set_constraint); cmaes: the constraints as a penalty
  pruner: successive_halving
  min_trials: 48  # the stopping rule (best improved < 2 % over the last third) from here
  improvement: 0.02
  startup_trials: 16
  seed: 0
  include_scenario_values: true  # trial 0
  include_hand_design: true  # trial 1: control/flexible_joint.py's hand design
  pareto: false  # true (or --pareto): p90 of Fig 4 RMS and of Fig 7 1 N std, the front
controllers:
  - name: multirate
    scenarios:
      - {scenario: diagrams/fig4_line.yaml#multirate}
      - {scenario: diagrams/fig7_force.yaml#multirate_1N, duration: 5.0}
    # the flexible-drive structure (docs/multirate.md): link-side estimate, collocated inner PI
    fixed: "{controller: {deflection_compensation: true}}"
    parameters:
      - {name: kp, distribution: loguniform, low: 1000.0, high: 16000.0}
      - {name: zeta, distribution: uniform, low: 0.5, high: 1.2}
      - {name: inner_d, distribution: loguniform, low: 0.3, high: 2.0}
      - {name: inner_d_wrist, distribution: loguniform, low: 0.2, high: 2.0}
      - {name: inner_i, distribution: uniform, low: 10.0, high: 80.0}
      - {name: feedforward_hz, distribution: loguniform, low: 8.0, high: 60.0}
      - {name: friction_scale, distribution: uniform, low: 0.0, high: 1.0}
      - {name: friction_velocity, distribution: choice, choices: [reference, trajectory]}
      - {name: force_gain, distribution: loguniform, low: 0.3, high: 3.0}
      - {name: force_damping, distribution: uniform, low: 60.0, high: 300.0}
      - {name: sensor_hz, distribution: loguniform, low: 5.0, high: 40.0}
    apply:
      - {field: controller.gains.kp_motion, rule: set, source: kp}
      - {field: controller.gains.kd_motion, rule: damping, source: kp, ratio: zeta}
      # D = J_m ω_v per joint (ω_v ≈ 900 rad/s × inner_d on joints 1–4, 1700 rad/s ×
      # inner_d_wrist on 5–7; docs/multirate.md)
      - {field: controller.collocated_kd, rule: scale, source: inner_d,
         base: [675.0, 675.0, 191.0, 191.0, 10.0, 10.0, 6.0], entries: [0, 1, 2, 3]}
      - {field: controller.collocated_kd, rule: scale, source: inner_d_wrist,
         base: [675.0, 675.0, 191.0, 191.0, 10.0, 10.0, 6.0], entries: [4, 5, 6]}
      - {field: controller.collocated_ki, rule: pi_ratio, source: controller.collocated_kd,
         ratio: inner_i}
      - {field: controller.feedforward_cutoff_hz, rule: set, source: feedforward_hz}
      - {field: controller.friction_compensation_scale, rule: set, source: friction_scale}
      - {field: controller.friction_velocity, rule: set, source: friction_velocity}
      - {field: controller.gains.kp_force, rule: scale, source: force_gain,
         base: [0.225, 0.225, 0.225, 0.225, 0.225, 0.225]}
      - {field: controller.gains.ki_force, rule: scale, source: force_gain,
         base: [4.5, 4.5, 4.5, 4.5, 4.5, 4.5]}
      - {field: controller.gains.kv_force, rule: set, source: force_damping}
      - {field: controller.sensor_cutoff_hz, rule: set, source: sensor_hz}
  - name: conventional
    scenarios:
      - {scenario: diagrams/fig4_line.yaml#conventional}
      - {scenario: diagrams/fig7_force.yaml#conventional_1N, duration: 5.0}
    fixed: "{controller: {deflection_compensation: true}}"
    parameters:
      - {name: kp, distribution: loguniform, low: 1000.0, high: 64000.0}
      - {name: zeta, distribution: uniform, low: 0.5, high: 1.2}
      - {name: period, distribution: choice, choices: ["0.0005", "0.001"]}
      - {name: velocity_hz, distribution: loguniform, low: 20.0, high: 500.0}
      - {name: friction_scale, distribution: uniform, low: 0.0, high: 1.0}
      - {name: friction_velocity, distribution: choice, choices: [measured, trajectory]}
      - {name: force_gain, distribution: loguniform, low: 0.3, high: 3.0}
      - {name: force_damping, distribution: uniform, low: 60.0, high: 300.0}
      - {name: sensor_hz, distribution: loguniform, low: 5.0, high: 40.0}
      - {name: null_gain, distribution: loguniform, low: 0.3, high: 3.0}
    apply:
      - {field: controller.gains.kp_motion, rule: set, source: kp}
      - {field: controller.gains.kd_motion, rule: damping, source: kp, ratio: zeta}
      - {field: controller.period, rule: set, source: period}
      - {field: controller.velocity_cutoff_hz, rule: set, source: velocity_hz}
      - {field: controller.friction_compensation_scale, rule: set, source: friction_scale}
      - {field: controller.friction_velocity, rule: set, source: friction_velocity}
      - {field: controller.gains.kp_force, rule: scale, source: force_gain,
         base: [0.225, 0.225, 0.225, 0.225, 0.225, 0.225]}
      - {field: controller.gains.ki_force, rule: scale, source: force_gain,
         base: [4.5, 4.5, 4.5, 4.5, 4.5, 4.5]}
      - {field: controller.gains.kv_force, rule: set, source: force_damping}
      - {field: controller.sensor_cutoff_hz, rule: set, source: sensor_hz}
      - {field: controller.gains.null_kp, rule: scale, source: null_gain,
         base: [50.0, 50.0, 50.0, 50.0, 50.0, 50.0, 50.0]}
