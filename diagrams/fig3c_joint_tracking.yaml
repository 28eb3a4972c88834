# Paper Fig 3c: the same arbitrary joint trajectory under independent joint PID (IJC) and
# under computed torque (CT) with the identified model. Default truth (friction, drive
# errors, quantised encoders); free space (no wall in reach).
_base: &base
  description: "Fig 3c: joint tracking of an arbitrary trajectory"
  duration: 6.0
  robot:
    wall:
      enabled: false
ijc:
  <<: *base
  controller:
    name: joint_pid
computed_torque:
  <<: *base
  controller:
    name: computed_torque
