# Composition (pa10_drake/scenario_files.py): top-level keys starting with `_` are blocks,
# the others scenarios. `inherit: [_a, _b]` deep-merges the blocks in order — later ones
# override earlier ones key by key, sibling keys kept — then the scenario's own keys on top.
# YAML merge keys (`<<:`) are refused: PyYAML releases disagree on their precedence.
# Paper Fig 3c: the same arbitrary joint trajectory under independent joint PID (IJC) and
# under computed torque (CT) with the identified model. Default truth (friction, drive
# errors, quantised encoders); free space (no wall in reach).
_base:
  description: "Fig 3c: joint tracking of an arbitrary trajectory"
  duration: 6.0
  robot:
    wall:
      enabled: false
ijc:
  inherit: [_base]
  controller: !JointPid {}
# Computed torque: per joint the ideal loop s³ + K_d s² + K_p s + K_i (K_d = 3ω, K_p = 3ω²,
# K_i = ω³, a triple pole at −ω), ω = 40 rad/s on joints 1–4 (the controller's default) and
# 120 rad/s on the wrist, 5–7 (issue 26, docs/reproduction.md "Fig 3c"). In torque units the
# gains are Â_jj K_p: with ω = 40 on every joint the wrist's were 30–60 N·m/rad against
# IJC's hand-tuned 150–400, so the friction estimate's error on the warm wrist (it was
# identified cold, docs/truth.md) moved the wrist by up to 31 mrad. The wrist drives' modes
# (85–456 Hz locked-motor, 3–15× the shoulder's and elbow's 21–29 Hz) allow the faster pole:
# E2 starts to ring at ω = 200, 160 is clean, 120 keeps a margin (clean at 0.4× the drive
# stiffness too).
computed_torque:
  inherit: [_base]
  controller: !ComputedTorque
    kp: [4800.0, 4800.0, 4800.0, 4800.0, 43200.0, 43200.0, 43200.0]  # [1/s²] 3ω²
    kd: [120.0, 120.0, 120.0, 120.0, 360.0, 360.0, 360.0]  # [1/s] 3ω
    ki: [64000.0, 64000.0, 64000.0, 64000.0, 1728000.0, 1728000.0, 1728000.0]  # [1/s³] ω³
