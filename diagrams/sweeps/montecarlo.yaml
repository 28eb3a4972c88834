# The verdict's Monte-Carlo (issue 15, docs/reproduction.md): both OSCs at their tuned gains
# (diagrams/fragments/tuned_gains.yaml, through the scenario files) on 32 sampled truths —
# drawn from the project's truth distribution (diagrams/fragments/truth_distribution.yaml,
# issue 26), like the tuning's (diagrams/tuning/tune.yaml) but with another seed, so no truth
# the gains were tuned on is in the test — on Fig 4 (the 0.2 m line) and Fig 7 at 1 N and 10 N.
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
  seed: 11  # the tuning's truths are seed 7: none of them is in this test
  inherit: [../fragments/truth_distribution.yaml]
metrics: [force_error_N.std, force_error_N.peak_to_peak, force_error_N.contact_loss_fraction,
          position_error_mm.rms, position_error_mm.max, position_error_encoder_mm.rms,
          torque.worst.rate_rms, torque.worst.saturated_fraction]
