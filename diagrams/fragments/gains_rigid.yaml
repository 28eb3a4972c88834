# The controllers' gains of the rigid-truth study (the first round's: the multi-rate OSC at the
# paper's K_mp 4000 / K_md 120 with its rigid-joint inner PI, the conventional OSC at
# scripts/tune_conventional.py's rigid-truth optimum K_mp 128000 / K_md 715.5, 2 kHz), with
# every field the flexible-drive tuning sets (fragments/tuned_gains.yaml) put back to what the
# rigid study ran. `scripts/reproduce_paper.py --truth rigid` applies it with truth_rigid.yaml.
_multirate:
  controller: !MultirateOsc
    gains:
      kp_motion: [4000.0, 4000.0, 4000.0, 4000.0, 4000.0, 4000.0]
      kd_motion: [120.0, 120.0, 120.0, 120.0, 120.0, 120.0]
      kp_force: [0.225, 0.225, 0.225, 0.225, 0.225, 0.225]
      ki_force: [4.5, 4.5, 4.5, 4.5, 4.5, 4.5]
      kv_force: [180.0, 180.0, 180.0, 180.0, 180.0, 180.0]
      null_kp: [50.0, 50.0, 50.0, 50.0, 50.0, 50.0, 50.0]
    collocated_kd: null
    collocated_ki: null
    feedforward_cutoff_hz: 0.0
    friction_compensation_scale: 1.0
    friction_velocity: reference
    sensor_cutoff_hz: 30.0
    deflection_compensation: false
_conventional:
  controller: !Osc
    period: 0.0005
    gains:
      kp_motion: [128000.0, 128000.0, 128000.0, 128000.0, 128000.0, 128000.0]
      kd_motion: [715.542, 715.542, 715.542, 715.542, 715.542, 715.542]
      kp_force: [0.225, 0.225, 0.225, 0.225, 0.225, 0.225]
      ki_force: [4.5, 4.5, 4.5, 4.5, 4.5, 4.5]
      kv_force: [180.0, 180.0, 180.0, 180.0, 180.0, 180.0]
      null_kp: [50.0, 50.0, 50.0, 50.0, 50.0, 50.0, 50.0]
    velocity_cutoff_hz: 0.0
    friction_compensation_scale: 1.0
    friction_velocity: measured
    sensor_cutoff_hz: 0.0
    deflection_compensation: false
