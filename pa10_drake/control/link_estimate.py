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

import math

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


def MakeLinkEstimator(deflection_compensation: bool, model: IdentifiedModel,
                      drive_estimate: DriveStiffnessEstimateConfig | None = None):
    """The `LinkStateEstimator` an OSC with `deflection_compensation` reads, on its own copy of
    the identified model; None without compensation or when the drives are known to be rigid
    (`drive_estimate.enabled` false: q̂ = θ̃)."""
    if not deflection_compensation or (drive_estimate is not None
                                       and not drive_estimate.enabled):
        return None
    return LinkStateEstimator(IdentifiedModelLike(model),
                              drive_estimate or DriveStiffnessEstimateConfig())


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


def DeflectedLinkAngles(theta, tau_g, J_wv, F, curve, q):
    """One fixed-point step q ← θ − τ̂_s⁻¹(ĝ + Ĵᵀ F_s), with ĝ = −tau_g (Drake's gravity
    force) and Ĵ from Drake's [ω; v] rows, in place on q (`LinkSideEstimate`'s step;
    `curve` rows K1, K2, K3, T1, T2, φ1, φ2)."""
    for i in range(N):
        # τ_L = ĝ(q) + Ĵ(q)ᵀ F_s  (Ĵ rows [v; ω] = Drake's rows 3..5, 0..2)
        JTF = 0.0
        for r in range(3):
            JTF += J_wv[3 + r, i] * F[r]
        for r in range(3):
            JTF += J_wv[r, i] * F[3 + r]
        tau = -tau_g[i] + JTF
        # φ(τ), the inverse of the three-segment curve (`spring_curve.SpringDeflection`)
        a = abs(tau)
        if a <= curve[3, i]:
            phi = a / curve[0, i]
        elif a <= curve[4, i]:
            phi = curve[5, i] + (a - curve[3, i]) / curve[1, i]
        else:
            phi = curve[6, i] + (a - curve[4, i]) / curve[2, i]
        q[i] = theta[i] - (phi if tau >= 0.0 else -phi)


try:  # compiled; the estimator runs the NumPy step without numba
    import numba

    CompiledDeflectedLinkAngles = numba.njit(cache=True)(DeflectedLinkAngles)
except ImportError:  # pragma: no cover
    CompiledDeflectedLinkAngles = None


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
        self._curve_rows = np.array(self._curve)
        self._zero6 = np.zeros(6)
        self.use_compiled_step(True)
        if self._step is not None:  # load the compiled step now (build time), not mid-run
            self._Estimate(np.zeros(N), np.zeros(6), np.zeros(N))

    def use_compiled_step(self, enabled: bool) -> None:
        """The compiled fixed-point step (default with numba) or the NumPy one."""
        self._step = CompiledDeflectedLinkAngles if enabled else None

    def _Estimate(self, theta, F, q):
        """q̂ into q by `iterations` compiled steps from q̂ = θ (`LinkSideEstimate`)."""
        q[:] = theta
        for _ in range(self._iterations):
            self._step(theta, *self._model.GravityAndJacobianRaw(q), F, self._curve_rows, q)

    def _Calc(self, context, output):
        x = self._x_port.Eval(context)
        F = self._F_port.Eval(context)
        if not math.isfinite(F.sum()) and not np.isfinite(F).all():
            F = self._zero6  # the controllers' own checks name the faulty sensor
        if self._step is not None and math.isfinite(x.sum()):
            value = output.get_mutable_value()
            self._Estimate(x[:N], F, value[:N])
            value[N:] = x[N:]
            return
        model = self._model

        def Load(q):
            # τ_L = ĝ(q) + Ĵ(q)ᵀ F_s
            return model.Gravity(q) + model.TipJacobian(q).T @ F

        q_hat = LinkSideEstimate(x[:N], Load, self._curve, self._iterations)
        output.SetFromVector(np.concatenate((q_hat, x[N:])))
