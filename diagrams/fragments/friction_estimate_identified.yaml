# Viscous + Coulomb friction estimate identified by scripts/identify_friction.py
{friction_estimate: {enabled: true, coulomb: [8.114, 7.712, 4.273, 3.764, 1.063, 1.034, 1.059], viscous: [10.01, 9.979, 5.0, 5.004, 2.001, 2.001, 2.001], sign_width: 0.01}}
