# Composition (pa10_drake/scenario_files.py): top-level keys starting with `_` are blocks,
# the others scenarios. `inherit: [_a, _b]` deep-merges the blocks in order — later ones
# override earlier ones key by key, sibling keys kept — then the scenario's own keys on top.
# YAML merge keys (`<<:`) are refused: PyYAML releases disagree on their precedence.
# Paper Fig 9: move 0.2 m along x while holding 20 N against a wall in y (the wall's normal
# is −y, face at y = 0.795 m). The PA10 starts with joint 1 at 90° (tool along +y, tip at
# (0, 0.779, 0.498) m, 6 mm from the wall), approaches at 4 mm/s until 0.5 N, ramps the
# force to 20 N in 1 s, waits 0.5 s, then moves +0.2 m in x in 4 s (min-jerk) and holds.
# `compliance_device` is the paper's baseline: a 1-DOF pneumatic force module on a
# position-controlled carrier (pa10_drake/compliance_device.py), same wall and load cell.
_base:
  description: "Fig 9: 20 N against the wall while moving 0.2 m along it"
  duration: 8.5
  robot:
    initial_q: [1.5708, 0.35, 0.0, 1.75, 0.0, -0.53, 0.0]
    wall:
      enabled: true
      position: [0.0, 0.795, 0.5]
      rpy: [0.0, 0.0, 1.5708]
  task_reference:
    kind: line
    line_displacement: [0.2, 0.0, 0.0]
    line_duration: 4.0
    trajectory_delay: 1.5
    force_enabled: true
    force_axis: 1
    force_target: 20.0
    force_ramp_time: 1.0
    approach_enabled: true
    approach_direction: [0.0, 1.0, 0.0]
    approach_speed: 0.004
    contact_threshold: 0.5
    approach_timeout: 4.0
# Both OSCs' gains: tuned by one robust procedure over sampled truths (issue 27: 8 truths)
# (`python scripts/tune.py diagrams/tuning/tune.yaml --write-fragment`, docs/tuning.md).
# The rigid-truth study uses fragments/gains_rigid.yaml instead (reproduce_paper.py --truth rigid).
_conventional:
  inherit: [fragments/tuned_gains.yaml#_conventional]
_multirate:
  inherit: [fragments/tuned_gains.yaml#_multirate]
# The paper's multi-rate OSC as written (fragments/paper_designs.yaml).
_multirate_paper:
  inherit: [fragments/paper_designs.yaml#_multirate]
multirate:
  inherit: [_base, _multirate]
conventional:
  inherit: [_base, _conventional]
multirate_paper:
  inherit: [_base, _multirate_paper]
compliance_device:
  inherit: [_base]
  controller: !ComplianceDevice
    force_target: 20.0
    motion_duration: 4.0
    motion_start_delay: 1.5
