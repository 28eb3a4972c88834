# Gains tuned by scripts/tune.py diagrams/tuning/tune.yaml (docs/tuning.md): the chosen trial
# of each controller's Optuna study over sampled truths. Scenario files inherit
# `fragments/tuned_gains.yaml#_<controller>`.
# Issue 27 (session 4): `scripts/tune.py diagrams/tuning/tune.yaml --pareto --truths 8
# --candidates 160 --resume --import-trials ...` (docs/tuning.md "Running the studies"): each
# front's lowest Fig 4 p90 with Fig 7 p90 <= 0.05 N among the gains whose force loop is stable
# on every wall of the truths' range (2e4-2e5 N/m): multi-rate trial 173 (0.112 mm, 0.0494 N;
# tpe8b's trial 103), conventional trial 232 (0.204 mm, 0.0491 N).
_multirate:
  controller: !MultirateOsc
    deflection_compensation: true
    gains:
      kp_motion:
      - 10648.534853491643
      - 10648.534853491643
      - 10648.534853491643
      - 10648.534853491643
      - 10648.534853491643
      - 10648.534853491643
      kd_motion:
      - 122.41726343468962
      - 122.41726343468962
      - 122.41726343468962
      - 122.41726343468962
      - 122.41726343468962
      - 122.41726343468962
      kp_force:
      - 0.28740882777870413
      - 0.28740882777870413
      - 0.28740882777870413
      - 0.28740882777870413
      - 0.28740882777870413
      - 0.28740882777870413
      ki_force:
      - 5.748176555574082
      - 5.748176555574082
      - 5.748176555574082
      - 5.748176555574082
      - 5.748176555574082
      - 5.748176555574082
      kv_force:
      - 276.2696315658448
      - 276.2696315658448
      - 276.2696315658448
      - 276.2696315658448
      - 276.2696315658448
      - 276.2696315658448
    collocated_kd:
    - 409.49552335821585
    - 409.49552335821585
    - 115.87206660950997
    - 115.87206660950997
    - 3.904039632938265
    - 3.904039632938265
    - 2.342423779762959
    collocated_ki:
    - 32375.10445633014
    - 32375.10445633014
    - 9160.955483198602
    - 9160.955483198602
    - 308.65707610547736
    - 308.65707610547736
    - 185.19424566328638
    feedforward_cutoff_hz: 50.60325151775221
    friction_compensation_scale: 0.43397872675093124
    friction_velocity: trajectory
    sensor_cutoff_hz: 6.119418891163049
_conventional:
  controller: !Osc
    deflection_compensation: true
    gains:
      kp_motion:
      - 17657.48113541219
      - 17657.48113541219
      - 17657.48113541219
      - 17657.48113541219
      - 17657.48113541219
      - 17657.48113541219
      kd_motion:
      - 192.83334233219406
      - 192.83334233219406
      - 192.83334233219406
      - 192.83334233219406
      - 192.83334233219406
      - 192.83334233219406
      kp_force:
      - 0.12295868395277723
      - 0.12295868395277723
      - 0.12295868395277723
      - 0.12295868395277723
      - 0.12295868395277723
      - 0.12295868395277723
      ki_force:
      - 2.4591736790555445
      - 2.4591736790555445
      - 2.4591736790555445
      - 2.4591736790555445
      - 2.4591736790555445
      - 2.4591736790555445
      kv_force:
      - 162.41120193870535
      - 162.41120193870535
      - 162.41120193870535
      - 162.41120193870535
      - 162.41120193870535
      - 162.41120193870535
      null_kp:
      - 17.310902658479556
      - 17.310902658479556
      - 17.310902658479556
      - 17.310902658479556
      - 17.310902658479556
      - 17.310902658479556
      - 17.310902658479556
    period: 0.0005
    velocity_cutoff_hz: 470.30044774309107
    friction_compensation_scale: 0.6574213472763929
    friction_velocity: trajectory
    sensor_cutoff_hz: 14.239992470285742
