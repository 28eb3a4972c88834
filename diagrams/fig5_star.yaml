# Composition (pa10_drake/scenario_files.py): top-level keys starting with `_` are blocks,
# the others scenarios. `inherit: [_a, _b]` deep-merges the blocks in order — later ones
# override earlier ones key by key, sibling keys kept — then the scenario's own keys on top.
# YAML merge keys (`<<:`) are refused: PyYAML releases disagree on their precedence.
# Paper Fig 5: star-like trajectory (5 points on a circle of radius 5 cm in the y–z plane,
# visited every second point), 2 s per segment (low speed) and 1 s (high speed: peak
# ~0.18 m/s, mean 0.095 m/s), same gains. Start pose as Fig 4, no wall in reach.
_base:
  metrics: {motion_start: 0.5}  # errors during the motion (after start_delay), not the start-up
  description: "Fig 5: star trajectory"
  robot:
    initial_q: [0.0, 0.35, 0.0, 1.75, 0.0, -0.53, 0.0]
    wall:
      enabled: false
  task_reference:
    kind: star
    start_delay: 0.5
    star_radius: 0.05
    star_points: 5
    star_step: 2
    star_plane: [1, 2]
# The two speeds differ only in the segment time (and the run's length: 5 segments + 1 s).
_low:
  duration: 14.5
  task_reference: {star_segment_time: 2.0}
_high:
  duration: 7.5
  task_reference: {star_segment_time: 1.0}
# Both OSCs' gains: tuned by one robust procedure over sampled truths (issue 27: 8 truths)
# (`python scripts/tune.py diagrams/tuning/tune.yaml --write-fragment`, docs/tuning.md).
# The rigid-truth study uses fragments/gains_rigid.yaml instead (reproduce_paper.py --truth rigid).
_conventional:
  inherit: [fragments/tuned_gains.yaml#_conventional]
_multirate:
  inherit: [fragments/tuned_gains.yaml#_multirate]
# The paper's multi-rate OSC as written (fragments/paper_designs.yaml): K_mp 4000, K_md 120
# "for all experiments", the same gains at both speeds.
_multirate_paper:
  inherit: [fragments/paper_designs.yaml#_multirate]
conventional_low_speed:
  inherit: [_base, _low, _conventional]
conventional_high_speed:
  inherit: [_base, _high, _conventional]
multirate_low_speed:
  inherit: [_base, _low, _multirate]
multirate_high_speed:
  inherit: [_base, _high, _multirate]
multirate_paper_low_speed:
  inherit: [_base, _low, _multirate_paper]
multirate_paper_high_speed:
  inherit: [_base, _high, _multirate_paper]
