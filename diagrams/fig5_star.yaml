# Paper Fig 5: star-like trajectory (5 points on a circle of radius 5 cm in the y–z plane,
# visited every second point), 2 s per segment (low speed) and 1 s (high speed: peak
# ~0.18 m/s, mean 0.095 m/s), same gains. Start pose as Fig 4, no wall in reach.
_base: &base
  metrics: {motion_start: 0.5}  # errors during the motion (after start_delay), not the start-up
  description: "Fig 5: star trajectory"
  robot:
    plant:
      initial_q: [0.0, 0.35, 0.0, 1.75, 0.0, -0.53, 0.0]
    wall:
      enabled: false
_low: &low
  duration: 14.5
  task_reference:
    kind: star
    start_delay: 0.5
    star_radius: 0.05
    star_points: 5
    star_step: 2
    star_plane: [1, 2]
    star_segment_time: 2.0
_high: &high
  duration: 7.5
  task_reference:
    kind: star
    start_delay: 0.5
    star_radius: 0.05
    star_points: 5
    star_step: 2
    star_plane: [1, 2]
    star_segment_time: 1.0
# Conventional OSC gains from `python scripts/tune_conventional.py` (grid K_mp 500…256000,
# ζ 0.7/1.0, 1 kHz/2 kHz on the Fig 4 move under the default truth; best RMS: K_mp 128000,
# K_md 715.5 (ζ = 1), 2 kHz — results/tuning/tuning.json). Used by every conventional run.
_conventional: &conventional
  name: osc
  osc:
    period: 0.0005
    gains:
      kp_motion: [128000.0, 128000.0, 128000.0, 128000.0, 128000.0, 128000.0]
      kd_motion: [715.542, 715.542, 715.542, 715.542, 715.542, 715.542]
conventional_low_speed:
  <<: [*low, *base]
  controller: *conventional
conventional_high_speed:
  <<: [*high, *base]
  controller: *conventional
multirate_low_speed:
  <<: [*low, *base]
  controller: {name: multirate_osc}
multirate_high_speed:
  <<: [*high, *base]
  controller: {name: multirate_osc}
