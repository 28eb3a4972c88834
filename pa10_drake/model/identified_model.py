"""The identified model the controllers use (never the truth plant).

A second MultibodyPlant parsed from the same URDF with perturbed inertial parameters:
per-link mass scale s_i, COM offset Δc_i, and an optional seeded random perturbation,

    m̂_i = s_i m_i (1 + ε_i),   ĉ_i = c_i + Δc_i + η_i,   Î_i = s_i I_i (about the COM)

with ε_i ~ N(0, σ_m²), η_i ~ N(0, σ_c² I). The sensor + tool assembly is a known payload
(its nominal values are kept). `IdentifiedModel` owns its context and answers, for a given
state (q, v): A (mass matrix), C (= C(q, v) v), g (gravity torque), J (6×7 at the tool tip,
rows [linear; angular], world frame), J̇v, and the tool-tip pose — by asking Drake, the
reference. The controllers' ticks use `chain` instead: the same perturbed arm read from the
plant's context once, as a compiled rigid-body model (`model/rigid_body.py`, one call per
state, tested against these Drake quantities).
"""


from dataclasses import dataclass, field

import numpy as np
from pydrake.math import RigidTransform
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import JacobianWrtVariable, SpatialInertia

from pa10_drake.common.config_check import (
    CheckFinite,
    CheckLength,
    CheckNonNegative,
    CheckPositive,
    CheckSeed,
)
from pa10_drake.common.pa10 import LINK_NAMES, N_JOINTS, ArmJoints, ParsePa10
from pa10_drake.model.rigid_body import ChainFromPlant, ModelQuantities

# Drake's spatial [ω; v] rows → the project's [v; ω] (docs/CONVENTIONS.md)
_LINEAR_FIRST = np.array([3, 4, 5, 0, 1, 2])


@dataclass
class IdentifiedModelConfig:
    """Errors of the identified dynamic model relative to the truth."""

    exact: bool = False  # True: identical to the truth plant's inertial parameters
    # Per-link mass scale link1..link7 [-] (estimated identification errors of ±3–8 %).
    mass_scale: list[float] = field(
        default_factory=lambda: [1.05, 0.95, 1.06, 0.94, 1.08, 0.92, 1.05]
    )
    # Per-link COM offset link1..link7, in the link frame [m].
    com_offset: list[list[float]] = field(
        default_factory=lambda: [
            [0.0, 0.0, 0.008],
            [0.0, 0.0, -0.010],
            [0.0, 0.0, 0.008],
            [0.0, 0.0, -0.008],
            [0.0, 0.0, 0.010],
            [0.0, 0.0, -0.004],
            [0.0, 0.0, 0.003],
        ]
    )
    rotor_inertia_scale: float = 1.0  # [-] scale on the reflected rotor inertias
    random_mass_std: float = 0.0  # [-] relative std of an extra random mass error
    random_com_std: float = 0.0  # [m] std of an extra random COM offset
    seed: int = 0

    def __post_init__(self):
        CheckLength("", "mass_scale", self.mass_scale, N_JOINTS)
        CheckPositive("", "mass_scale", self.mass_scale)
        CheckLength("", "com_offset", self.com_offset, N_JOINTS)
        for i, c in enumerate(self.com_offset):
            CheckLength("", f"com_offset[{i}]", c, 3)
        CheckFinite("", "com_offset", self.com_offset)
        CheckPositive("", "rotor_inertia_scale", self.rotor_inertia_scale)
        CheckNonNegative("", "random_mass_std", self.random_mass_std)
        CheckNonNegative("", "random_com_std", self.random_com_std)
        CheckSeed("", "seed", self.seed)


class IdentifiedModel:
    """Owns a perturbed copy of the PA10 plant and its context (module docstring)."""

    def __init__(self, config: IdentifiedModelConfig):
        self.config = config
        self.plant = MultibodyPlant(time_step=0.0)
        self.instance = ParsePa10(self.plant)
        self.plant.Finalize()
        self.context = self.plant.CreateDefaultContext()
        self._tip = self.plant.GetFrameByName("tool_tip")
        self._world = self.plant.world_frame()
        self._zero3 = np.zeros(3)
        self._joints = ArmJoints(self.plant, self.instance)
        self.effort_limit = np.array(
            [
                self.plant.get_joint_actuator(a).effort_limit()
                for a in self.plant.GetJointActuatorIndices(self.instance)
            ]
        )
        if not config.exact:
            self._Perturb()
        # The same arm compiled: the controllers' model (`model/rigid_body.py`)
        self.chain = ChainFromPlant(self.plant, self.context, self._joints, self._tip)

    def _Perturb(self):
        cfg = self.config
        rng = np.random.default_rng(cfg.seed)
        for i, name in enumerate(LINK_NAMES):
            body = self.plant.GetBodyByName(name, self.instance)
            M = body.default_spatial_inertia()  # about the body origin
            m = M.get_mass()
            p_com = M.get_com()
            I_com = M.Shift(p_com).CalcRotationalInertia()  # about the COM
            scale = cfg.mass_scale[i] * (1.0 + cfg.random_mass_std * rng.standard_normal())
            dc = np.asarray(cfg.com_offset[i]) + cfg.random_com_std * rng.standard_normal(3)
            # m̂ = s m, ĉ = c + Δc, Î_com = s I_com
            M_hat = SpatialInertia.MakeFromCentralInertia(m * scale, p_com + dc, I_com * scale)
            body.SetSpatialInertiaInBodyFrame(self.context, M_hat)
        if cfg.rotor_inertia_scale != 1.0:
            for a in self.plant.GetJointActuatorIndices(self.instance):
                act = self.plant.get_joint_actuator(a)
                act.SetRotorInertia(
                    self.context, act.default_rotor_inertia() * cfg.rotor_inertia_scale
                )

    def SetState(self, q: np.ndarray, v: np.ndarray) -> None:
        self.plant.SetPositions(self.context, self.instance, q)
        self.plant.SetVelocities(self.context, self.instance, v)

    def Evaluate(self, q: np.ndarray, v: np.ndarray) -> ModelQuantities:
        """All model quantities at (q, v), each computed once, by Drake."""
        plant, ctx = self.plant, self.context
        plant.SetPositionsAndVelocities(ctx, self.instance, np.concatenate([q, v]))
        kV, tip, zero3, world = JacobianWrtVariable.kV, self._tip, self._zero3, self._world
        X = tip.CalcPoseInWorld(ctx).GetAsMatrix34()
        return ModelQuantities(
            plant.CalcMassMatrix(ctx), plant.CalcBiasTerm(ctx),
            -plant.CalcGravityGeneralizedForces(ctx),
            plant.CalcJacobianSpatialVelocity(ctx, kV, tip, zero3, world, world)[_LINEAR_FIRST],
            plant.CalcBiasSpatialAcceleration(ctx, kV, tip, zero3, world, world).get_coeffs()[
                _LINEAR_FIRST],
            X[:, 3], X[:, :3])

    def MassMatrix(self, q: np.ndarray) -> np.ndarray:
        self.SetState(q, np.zeros(N_JOINTS))
        return self.plant.CalcMassMatrix(self.context)

    def Gravity(self, q: np.ndarray) -> np.ndarray:
        self.SetState(q, np.zeros(N_JOINTS))
        return -self.plant.CalcGravityGeneralizedForces(self.context)

    def JointDynamics(self, q: np.ndarray, v: np.ndarray):
        """(A, C, g) only: the cheaper subset a joint-space controller needs."""
        self.SetState(q, v)
        plant, ctx = self.plant, self.context
        return (
            plant.CalcMassMatrix(ctx),
            plant.CalcBiasTerm(ctx),
            -plant.CalcGravityGeneralizedForces(ctx),
        )

    def ToolTipPose(self, q: np.ndarray) -> RigidTransform:
        self.plant.SetPositions(self.context, self.instance, q)
        return self._tip.CalcPoseInWorld(self.context)

    def TipJacobian(self, q: np.ndarray) -> np.ndarray:
        self.plant.SetPositions(self.context, self.instance, q)
        return self._TipJacobian()

    def _TipJacobian(self) -> np.ndarray:
        """J = [J_v; J_ω] at the tool tip, world, at the context's positions."""
        J_wv = self.plant.CalcJacobianSpatialVelocity(
            self.context, JacobianWrtVariable.kV, self._tip, self._zero3, self._world, self._world
        )
        return J_wv[_LINEAR_FIRST]  # Drake's [ω; v] rows → [v; ω]
