"""Identifying the truth as a lab would, from what the robot's sensors show: the joint
friction (velocity sweeps and breakaway ramps) and the drives' stiffness (motors braked).

    friction_rig.py              the rig: the truth robot on a joint-velocity servo
    friction_identification.py   the friction experiment, its fit and the estimate fragment
    stiffness_identification.py  the stiffness experiment and its fit
"""
