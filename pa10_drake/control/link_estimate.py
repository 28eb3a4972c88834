"""The link angles a controller infers from its motor encoders and the identified drive
stiffness (deflection compensation; docs/multirate.md).

With flexible drives the encoders read the motors, θ = q + φ, where the harmonic drive's
deflection φ = τ_s⁻¹(τ_t) carries the torque the gear transmits. At the experiments' speeds
that torque is the identified model's static load — gravity and the sensed contact wrench —
so the link-side estimate solves

    q̂ = θ − τ̂_s⁻¹( ĝ(q̂) + Ĵ(q̂)ᵀ F_s )                 (fixed point, 2 iterations)

with τ̂_s the identified three-segment curve (`model/drive_estimate.py`), ĝ, Ĵ the identified
model's, F_s the wrist sensor's reading (the tool's wrench on the environment). The velocity
is left as the encoders give it (the deflection's rate is small and noisy to differentiate).
At 42 N·m of shoulder gravity φ is 7e-4 rad: ≈ 0.7 mm at the tool.
"""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import LeafSystem

from pa10_drake.common.spring_curve import MakeSpringCurve, SpringDeflection
from pa10_drake.model.drive_estimate import DriveStiffnessEstimateConfig
from pa10_drake.model.identified_model import IdentifiedModel

N = 7


def IdentifiedModelLike(model: IdentifiedModel) -> IdentifiedModel:
    """A second instance of the same identified model (its own context, so the estimator's
    evaluations at q̂ do not disturb the controllers' cached ones)."""
    return IdentifiedModel(model.config)


def LinkSideEstimate(theta: np.ndarray, load_torque, curve, iterations: int = 2) -> np.ndarray:
    """q̂ = θ − τ̂_s⁻¹(τ_L(q̂)) by fixed-point iteration from q̂ = θ.

    Args:
        theta: motor angles in link units [rad].
        load_torque: q → the torque the drives transmit at q [N·m] (ĝ + Ĵᵀ F_s).
        curve: the identified `SpringCurve`.
    """
    q = np.array(theta, dtype=float)
    for _ in range(iterations):
        q = theta - SpringDeflection(load_torque(q), curve)
    return q


class LinkStateEstimator(LeafSystem):
    """[q̂; ṽ] from the encoders' [θ̃; ṽ] and the wrist sensor (module docstring).

    .. pydrake_system::

        name: link_estimate
        input_ports:
        - measured_state
        - measured_wrench
        output_ports:
        - link_state

    * ``measured_state`` [θ̃; ṽ] (14) [rad, rad/s]; ``measured_wrench`` F_s (6, [f; n] of the
      tool on the environment, world); ``link_state`` [q̂; ṽ] (14), direct feedthrough.
    """

    def __init__(self, model: IdentifiedModel, estimate: DriveStiffnessEstimateConfig,
                 iterations: int = 2):
        super().__init__()
        self._model = model
        self._curve = MakeSpringCurve(estimate)
        self._iterations = iterations
        self._x_port = self.DeclareVectorInputPort(name="measured_state", size=2 * N)
        self._F_port = self.DeclareVectorInputPort(name="measured_wrench", size=6)
        self.DeclareVectorOutputPort(name="link_state", size=2 * N, calc=self._Calc)

    def _Calc(self, context, output):
        x = self._x_port.Eval(context)
        F = self._F_port.Eval(context)
        if not np.all(np.isfinite(F)):
            F = np.zeros(6)  # the controllers' own checks name the faulty sensor
        model = self._model

        def Load(q):
            # τ_L = ĝ(q) + Ĵ(q)ᵀ F_s
            return model.Gravity(q) + model.TipJacobian(q).T @ F

        q_hat = LinkSideEstimate(x[:N], Load, self._curve, self._iterations)
        output.SetFromVector(np.concatenate((q_hat, x[N:])))
