"""The link angles a controller infers from its motor encoders and the identified drive
stiffness (deflection compensation; docs/multirate.md).

With flexible drives the encoders read the motors, θ = q + φ, where the harmonic drive's
deflection φ = τ_s⁻¹(τ_t) carries the torque the gear transmits. At the experiments' speeds
that torque is the identified model's static load — gravity and the sensed contact wrench —
so the link-side estimate solves

    q̂ = θ − τ̂_s⁻¹( ĝ(q̂) + Ĵ(q̂)ᵀ F_s )                 (fixed point, 2 iterations)

with τ̂_s the identified three-segment curve (`model/drive_estimate.py`,
`common/spring_curve.py`), ĝ, Ĵ the identified model's (`model/rigid_body.py`), F_s the
wrist sensor's reading (the tool's wrench on the environment). The velocity is left as the
encoders give it (the deflection's rate is small and noisy to differentiate). At 42 N·m of
shoulder gravity φ is 7e-4 rad: ≈ 0.7 mm at the tool. Both OSC ticks evaluate it first, in
their own compiled call (`osc_law.LawState`), when `deflection_compensation` is on and the
drives are not known to be rigid (`drive_estimate.enabled`).
"""

from __future__ import annotations

import numpy as np

from pa10_drake.common import spring_curve
from pa10_drake.common.compiled import Compiled
from pa10_drake.common.records import MakeRecord
from pa10_drake.common.spring_curve import MakeSpringCurve, SpringCurve
from pa10_drake.model import rigid_body
from pa10_drake.model.drive_estimate import DriveStiffnessEstimateConfig

N = 7
# Fixed-point iterations of the estimate (the deflection is a few 1e-4 rad: two are enough)
ITERATIONS = 2
# The identified spring curve as a record (`SpringCurve`'s fields, 7 each)
SPRING_CURVE = np.dtype([(name, "f8", (N,)) for name in SpringCurve._fields])
# φ(τ), the inverse of the three-segment curve (the one in `common/spring_curve.py`), compiled
SpringDeflection = Compiled(spring_curve.SpringDeflection)


def UsesLinkEstimate(deflection_compensation: bool,
                     drive_estimate: DriveStiffnessEstimateConfig | None) -> bool:
    """Whether an OSC with `deflection_compensation` runs on q̂: not when the drives are known
    to be rigid (`drive_estimate.enabled` false: q̂ = θ̃)."""
    return deflection_compensation and (drive_estimate is None or drive_estimate.enabled)


def SpringCurveRecord(drive_estimate: DriveStiffnessEstimateConfig | None):
    """The identified curve as a `SPRING_CURVE` record (the defaults when None)."""
    return MakeRecord(SPRING_CURVE, MakeSpringCurve(drive_estimate
                                                    or DriveStiffnessEstimateConfig()))[0]


@Compiled
def LinkSideEstimate(chain, theta, F_sensor, curve, iterations=ITERATIONS):
    """q̂ = θ − τ̂_s⁻¹(ĝ(q̂) + Ĵ(q̂)ᵀ F_s) by fixed-point iteration from q̂ = θ.

    Args:
        chain: the identified arm (`rigid_body.ChainFromPlant`'s record).
        theta: motor angles in link units [rad].
        F_sensor: the wrist sensor's wrench [f; n] on the environment, world (6).
        curve: the identified spring curve (a `SpringCurve` or its record).
    """
    q = theta.copy()
    for _ in range(iterations):
        g, J = rigid_body.GravityAndJacobian(chain, q)
        # q̂ ← θ − τ̂_s⁻¹(τ_L(q̂)), τ_L = ĝ(q̂) + Ĵ(q̂)ᵀ F_s
        q = theta - SpringDeflection(g + J.T @ F_sensor, curve)
    return q
