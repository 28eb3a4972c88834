# The truth's least-known parameters tested against what a real PA10 showed (issue 26,
# docs/reproduction.md "The truth against the real arm"). On every truth of the grid:
# - the paper's baseline observations, the only real-arm measurements this project has:
#   Fig 3c (computed torque with the identified model clearly better than independent joint
#   control) and Fig 7c (the paper's conventional OSC, eq 16 as written, cannot hold 1 N, at
#   1 kHz and at 8 kHz);
# - as predictions, not used to choose the truths: the multi-rate OSC's Fig 4, 5 (high speed)
#   and 7 (1 N) metrics, as the paper wrote it (fragments/paper_designs.yaml: its inner law,
#   K_mp 4000) and as tuned here (fragments/tuned_gains.yaml).
# The grid (each axis a factor on the default truth's values, with the controllers' own
# identified estimates following the arm, as a lab would identify them on it):
# - drive stiffness ×0.4–1.0 of the catalogue's gear-only value (an upper bound: a real joint
#   adds its bearing, housing and link compliance; docs/truth.md), all three segments, and
#   the identified stiffness (scripts/identify_stiffness.py finds the truth's within 1 %); the
#   structural damping is kept, so ζ rises from 0.05 to 0.08 at ×0.4 (literature 0.02–0.1);
# - friction ×0.7–2: the whole friction torque (Coulomb, breakaway, viscous and the load
#   dependence), and the identified estimate with it (identified on that arm, cold, as the
#   default's: scripts/identify_friction.py);
# - wall stiffness 2e4 and 2e5 N/m (the Monte-Carlo's range; the default 5e4 lies between),
#   for the force runs only (`only`: the free-space runs do not see the wall).
# Fig 7 runs last 5 s here (contact ≈ 2 s, ramp to 3 s, window 3.5–5 s, as the tuning's).
#   python scripts/sweep.py diagrams/sweeps/paper_consistency.yaml --workers 2 \
#       --out results/sweeps/paper_consistency
#   python scripts/paper_consistency.py results/sweeps/paper_consistency --docs
scenario_file: diagrams/fig7_force.yaml
scenarios: [fig3c_joint_tracking.yaml#ijc, fig3c_joint_tracking.yaml#computed_torque,
            conventional_paper_1N, conventional_paper_8kHz_1N,
            multirate_paper_1N, multirate_1N,
            fig4_line.yaml#multirate_paper, fig4_line.yaml#multirate,
            fig5_star.yaml#multirate_paper_high_speed, fig5_star.yaml#multirate_high_speed]
grid:
  - {field: robot.drive.stiffness_k1, mode: scale, values: [0.4, 0.6, 0.8, 1.0],
     also: [robot.drive.stiffness_k2, robot.drive.stiffness_k3, drive_estimate.stiffness_k1,
            drive_estimate.stiffness_k2, drive_estimate.stiffness_k3]}
  - {field: robot.friction.coulomb, mode: scale, values: [0.7, 1.0, 1.4, 2.0],
     also: [robot.friction.static, robot.friction.viscous, robot.friction.load_coefficient,
            friction_estimate.coulomb, friction_estimate.viscous]}
  - {field: robot.wall.stiffness, values: [2.0e4, 2.0e5],
     only: [conventional_paper_1N, conventional_paper_8kHz_1N, multirate_paper_1N,
            multirate_1N]}
  - {field: duration, values: [5.0],
     only: [conventional_paper_1N, conventional_paper_8kHz_1N, multirate_paper_1N,
            multirate_1N]}
metrics: [joint_error_mrad.rms, joint_error_mrad.per_joint_rms, joint_error_mrad.per_joint_max,
          joint_error_encoder_mrad.rms, joint_error_encoder_mrad.per_joint_rms,
          joint_error_encoder_mrad.per_joint_max,
          force_error_N.std, force_error_N.peak_to_peak, force_error_N.contact_loss_fraction,
          force_error_N.rms, force_error_N.rms_from_contact,
          position_error_mm.rms, position_error_mm.max,
          position_error_encoder_mm.rms, position_error_encoder_mm.max,
          torque.worst.saturated_fraction, torque.worst.rate_rms]
map: {x: robot.drive.stiffness_k1, y: robot.friction.coulomb,
      metric: force_error_N.peak_to_peak}
compare:
  - [fig3c_joint_tracking.yaml#ijc, fig3c_joint_tracking.yaml#computed_torque]
  - [conventional_paper_1N, conventional_paper_8kHz_1N]
  - [multirate_paper_1N, multirate_1N]
  - [fig4_line.yaml#multirate_paper, fig4_line.yaml#multirate]
  - [fig5_star.yaml#multirate_paper_high_speed, fig5_star.yaml#multirate_high_speed]
