# The choice on replicates (scripts/tune_noise.py DIR --rechoose, DIR = pareto8k;
# docs/tuning.md): each front's candidates run 3 times, each truth's metrics their median, the
# spec's rule on those values: multirate trial 84 (0.1639, 0.04507), conventional trial 209
# (0.2325, 0.04864).
# Issue 27 (session 5): the fronts of `scripts/tune.py diagrams/tuning/tune.yaml --pareto
# --truths 8 --candidates 240 --resume --import-trials ...` (both stopped by the rule: 84 and 168
# own trials), then `scripts/tune_noise.py DIR --rechoose --replicates 3` on their first two
# layers (47 candidates, 1504 runs). The single-draw choice before it (session 4): multi-rate
# trial 173 (0.112 mm, 0.0494 N; 0.0623 N on replicates), conventional 232 (0.204 mm,
# 0.0491 N; 0.0521 N on replicates).
# Gains tuned by scripts/tune.py diagrams/tuning/tune.yaml (docs/tuning.md): the chosen trial
# of each controller's Optuna study over sampled truths. Scenario files inherit
# `fragments/tuned_gains.yaml#_<controller>`.
_multirate:
  controller: !MultirateOsc
    deflection_compensation: true
    gains:
      kp_motion:
      - 6330.696732838489
      - 6330.696732838489
      - 6330.696732838489
      - 6330.696732838489
      - 6330.696732838489
      - 6330.696732838489
      kd_motion:
      - 118.44359220027917
      - 118.44359220027917
      - 118.44359220027917
      - 118.44359220027917
      - 118.44359220027917
      - 118.44359220027917
      kp_force:
      - 0.10019596275034974
      - 0.10019596275034974
      - 0.10019596275034974
      - 0.10019596275034974
      - 0.10019596275034974
      - 0.10019596275034974
      ki_force:
      - 2.003919255006995
      - 2.003919255006995
      - 2.003919255006995
      - 2.003919255006995
      - 2.003919255006995
      - 2.003919255006995
      kv_force:
      - 245.07491784123187
      - 245.07491784123187
      - 245.07491784123187
      - 245.07491784123187
      - 245.07491784123187
      - 245.07491784123187
    collocated_kd:
    - 355.3023548811936
    - 355.3023548811936
    - 100.5374070849007
    - 100.5374070849007
    - 6.032434361517359
    - 6.032434361517359
    - 3.619460616910415
    collocated_ki:
    - 20885.896605402715
    - 20885.896605402715
    - 5909.935187602842
    - 5909.935187602842
    - 354.6072763735543
    - 354.6072763735543
    - 212.7643658241326
    feedforward_cutoff_hz: 31.732945796632357
    friction_compensation_scale: 0.5213979806584061
    friction_velocity: trajectory
    sensor_cutoff_hz: 8.224331958162695
_conventional:
  controller: !Osc
    deflection_compensation: true
    gains:
      kp_motion:
      - 14536.24741160487
      - 14536.24741160487
      - 14536.24741160487
      - 14536.24741160487
      - 14536.24741160487
      - 14536.24741160487
      kd_motion:
      - 172.612471553293
      - 172.612471553293
      - 172.612471553293
      - 172.612471553293
      - 172.612471553293
      - 172.612471553293
      kp_force:
      - 0.12178312515857614
      - 0.12178312515857614
      - 0.12178312515857614
      - 0.12178312515857614
      - 0.12178312515857614
      - 0.12178312515857614
      ki_force:
      - 2.435662503171523
      - 2.435662503171523
      - 2.435662503171523
      - 2.435662503171523
      - 2.435662503171523
      - 2.435662503171523
      kv_force:
      - 164.1506508919677
      - 164.1506508919677
      - 164.1506508919677
      - 164.1506508919677
      - 164.1506508919677
      - 164.1506508919677
      null_kp:
      - 15.410765069518618
      - 15.410765069518618
      - 15.410765069518618
      - 15.410765069518618
      - 15.410765069518618
      - 15.410765069518618
      - 15.410765069518618
    period: 0.0005
    velocity_cutoff_hz: 449.8921823261185
    friction_compensation_scale: 0.6770269139216485
    friction_velocity: trajectory
    sensor_cutoff_hz: 13.732498050576794
