# Viscous + Coulomb friction estimate identified by scripts/identify_friction.py, as a lab
# would: once, on the default (flexible-drive) truth just after power-on (cold), at one pose
# (the Fig 4 start pose), through the motor encoders and the commanded torque (so the
# torque-constant errors and the load the drives carry there are in it). The controllers'
# defaults (pa10_drake/model/friction_estimate.py); its error against the truth over the
# experiments' poses, loads and times is in docs/truth.md.
#   python scripts/identify_friction.py   (results/friction_identification/)
{friction_estimate: {enabled: true, coulomb: [7.661, 13.32, 5.264, 7.399, 1.686, 1.722, 1.684], viscous: [2.659, 5.741, 0.7056, 2.379, 0.0, 0.09604, 0.0], sign_width: 0.01}}
