# Composition (pa10_drake/scenario_files.py): top-level keys starting with `_` are blocks,
# the others scenarios. `inherit: [_a, _b]` deep-merges the blocks in order — later ones
# override earlier ones key by key, sibling keys kept — then the scenario's own keys on top.
# YAML merge keys (`<<:`) are refused: PyYAML releases disagree on their precedence.
# Paper Fig 6: hold the tool-tip pose while the null-space posture moves joint 1 along a
# sinusoid (eqs 13–15), two different null trajectories: (a) 0.15 rad at 0.2 Hz,
# (b) 0.30 rad at 0.4 Hz. Start pose as Fig 4, no wall in reach.
_base:
  metrics: {motion_start: 0.5}  # errors during the motion (after start_delay), not the start-up
  description: "Fig 6: null-space sinusoid on joint 1 while holding the pose"
  duration: 6.0
  robot:
    initial_q: [0.0, 0.35, 0.0, 1.75, 0.0, -0.53, 0.0]
    wall:
      enabled: false
  task_reference:
    kind: hold
    start_delay: 0.5
    null_joint: 0
_a:
  task_reference: {null_amplitude: 0.15, null_frequency: 0.2}
_b:
  task_reference: {null_amplitude: 0.30, null_frequency: 0.4}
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
conventional_null_a:
  inherit: [_base, _a, _conventional]
conventional_null_b:
  inherit: [_base, _b, _conventional]
multirate_null_a:
  inherit: [_base, _a, _multirate]
multirate_null_b:
  inherit: [_base, _b, _multirate]
multirate_paper_null_a:
  inherit: [_base, _a, _multirate_paper]
multirate_paper_null_b:
  inherit: [_base, _b, _multirate_paper]
