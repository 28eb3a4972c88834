# Paper Fig 5: star-like trajectory (5 points on a circle of radius 5 cm in the y–z plane,
# visited every second point), 2 s per segment (low speed) and 1 s (high speed: peak
# ~0.18 m/s, mean 0.095 m/s), same gains. Start pose as Fig 4, no wall in reach.
_base: &base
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
conventional_low_speed:
  <<: [*low, *base]
  controller: {name: osc}
conventional_high_speed:
  <<: [*high, *base]
  controller: {name: osc}
multirate_low_speed:
  <<: [*low, *base]
  controller: {name: multirate_osc}
multirate_high_speed:
  <<: [*high, *base]
  controller: {name: multirate_osc}
