# Composition (pa10_drake/scenario_files.py): top-level keys starting with `_` are blocks,
# the others scenarios. `inherit: [_a, _b]` deep-merges the blocks in order — later ones
# override earlier ones key by key, sibling keys kept — then the scenario's own keys on top.
# YAML merge keys (`<<:`) are refused: PyYAML releases disagree on their precedence.
# Paper Fig 4: the tool tip moves 0.2 m in +y (base frame) in 2 s, conventional OSC vs
# multi-rate OSC, same truth, sensors and identified model.
# Start pose q0 = [0, 0.35, 0, 1.75, 0, -0.53, 0] rad: elbow bent 100°, tool horizontal
# along +x, tip at (0.779, 0, 0.498) m; J's condition number ≈ 12 along the whole line
# (σ_min(J) ≈ 0.17), well away from singularities. No wall in reach.
_base:
  metrics: {motion_start: 0.5}  # errors during the motion (after start_delay), not the start-up
  description: "Fig 4: 0.2 m straight line in +y in 2 s"
  duration: 3.0
  robot:
    initial_q: [0.0, 0.35, 0.0, 1.75, 0.0, -0.53, 0.0]
    wall:
      enabled: false
  task_reference:
    kind: line
    start_delay: 0.5
    line_displacement: [0.0, 0.2, 0.0]
    line_duration: 2.0
# Exact model, no friction, ideal sensors, exact drive (the "simulation" of the paper).
# The plant integrates at 1e-4 s here: at 5e-4 s the discrete plant's own step leaves
# ~0.1 mm of lag at 0.17 m/s whatever the gains (measured: 0.097 mm at K_mp 4000,
# 0.094 mm at 16000, 0.035 mm with a 1e-4 s step).
_ideal:
  inherit: [fragments/truth_ideal.yaml]
# Both OSCs' gains: tuned by one robust procedure over sampled truths (issue 27: 8 truths)
# (`python scripts/tune.py diagrams/tuning/tune.yaml --write-fragment`, docs/tuning.md).
# The rigid-truth study uses fragments/gains_rigid.yaml instead (reproduce_paper.py --truth rigid).
_conventional:
  inherit: [fragments/tuned_gains.yaml#_conventional]
_multirate:
  inherit: [fragments/tuned_gains.yaml#_multirate]
# The paper's own designs, as written (fragments/paper_designs.yaml).
_conventional_paper:
  inherit: [fragments/paper_designs.yaml#_conventional]
_multirate_paper:
  inherit: [fragments/paper_designs.yaml#_multirate]
conventional:
  inherit: [_base, _conventional]
conventional_ideal:
  inherit: [_base, _ideal, _conventional]
multirate:
  inherit: [_base, _multirate]
multirate_ideal:
  inherit: [_base, _ideal, _multirate]
conventional_paper:
  inherit: [_base, _conventional_paper]
multirate_paper:
  inherit: [_base, _multirate_paper]
