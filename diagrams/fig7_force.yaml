# Composition (pa10_drake/scenario_files.py): top-level keys starting with `_` are blocks,
# the others scenarios. `inherit: [_a, _b]` deep-merges the blocks in order — later ones
# override earlier ones key by key, sibling keys kept — then the scenario's own keys on top.
# YAML merge keys (`<<:`) are refused: PyYAML releases disagree on their precedence.
# Paper Fig 7: contact force regulation along x (base frame); y, z and orientation are
# motion controlled. The tool tip starts 6 mm from a compliant wall (face at x = 0.795 m,
# normal −x, 5e4 N/m in series with the stiff tip), approaches at 4 mm/s (impact peak ≈ v·√(kΛ) ≈ 2 N) until the wrist
# sensor reads 0.5 N along x, then ramps the force set-point to the target in 1 s and holds.
_base:
  description: "Fig 7: force regulation along x"
  duration: 7.0
  robot:
    initial_q: [0.0, 0.35, 0.0, 1.75, 0.0, -0.53, 0.0]
    wall:
      enabled: true
      position: [0.795, 0.0, 0.5]
      rpy: [0.0, 0.0, 0.0]
  task_reference:
    kind: hold
    force_enabled: true
    force_axis: 0
    force_target: 1.0
    force_ramp_time: 1.0
    approach_enabled: true
    approach_direction: [1.0, 0.0, 0.0]
    approach_speed: 0.004
    contact_threshold: 0.5
    approach_timeout: 4.0
_10N:
  task_reference: {force_target: 10.0}
_ideal:
  inherit: [fragments/truth_ideal.yaml]
# Both OSCs' gains: tuned by one robust procedure over sampled truths (issue 27: 8 truths)
# (`python scripts/tune.py diagrams/tuning/tune.yaml --write-fragment`, docs/tuning.md).
# The rigid-truth study uses fragments/gains_rigid.yaml instead (reproduce_paper.py --truth rigid).
_conventional:
  inherit: [fragments/tuned_gains.yaml#_conventional]
_multirate:
  inherit: [fragments/tuned_gains.yaml#_multirate]
# The paper's own designs, as written (docs/reproduction.md, "The paper's designs"):
# fragments/paper_designs.yaml says which config options express each equation, and what the
# paper leaves open (taken from the tuned blocks). `_8kHz` runs the conventional OSC at the
# 8 kHz of the paper's ref [15] with the plant step, the encoders and the wrist sensor at
# 1.25e-4 s too (everything else of the truth unchanged).
_conventional_paper:
  inherit: [fragments/paper_designs.yaml#_conventional]
_multirate_paper:
  inherit: [fragments/paper_designs.yaml#_multirate]
_8kHz:
  inherit: [fragments/paper_designs.yaml#_8kHz]
conventional_1N:
  inherit: [_base, _conventional]
conventional_10N:
  inherit: [_base, _10N, _conventional]
conventional_1N_ideal:
  inherit: [_base, _ideal, _conventional]
multirate_1N:
  inherit: [_base, _multirate]
multirate_10N:
  inherit: [_base, _10N, _multirate]
multirate_1N_ideal:
  inherit: [_base, _ideal, _multirate]
conventional_paper_1N:
  inherit: [_base, _conventional_paper]
conventional_paper_10N:
  inherit: [_base, _10N, _conventional_paper]
conventional_paper_8kHz_1N:
  inherit: [_base, _conventional_paper, _8kHz]
conventional_paper_8kHz_10N:
  inherit: [_base, _10N, _conventional_paper, _8kHz]
multirate_paper_1N:
  inherit: [_base, _multirate_paper]
multirate_paper_10N:
  inherit: [_base, _10N, _multirate_paper]
