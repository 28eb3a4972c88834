"""Joint-space references (task-space references live in `task.py`).

Every reference source is a system whose output ports are named like the controller input
ports they feed (`desired_state`, `desired_acceleration` here; `pose_desired`, … for task
space), so `MakeDiagram` wires any controller to any source by port name.

Joint trajectory: a C²-continuous cubic spline (Drake `PiecewisePolynomial`) through
q(t_i) = q₀ + Δq_i with zero velocity at both ends; held at its last knot afterwards.

.. pydrake_system::
    name: joint_reference
    output_ports:
    - desired_state ([q_d; q̇_d], 14)
    - desired_acceleration (q̈_d, 7)
"""


from dataclasses import dataclass, field

import numpy as np
from pydrake.systems.framework import Diagram, DiagramBuilder, LeafSystem
from pydrake.systems.primitives import Demultiplexer
from pydrake.trajectories import PiecewisePolynomial

from pa10_drake.common.config_check import CheckFinite, CheckLength, ConfigError

N = 7


@dataclass
class JointReferenceConfig:
    """Knots of a smooth joint trajectory, as offsets from the initial configuration."""

    times: list[float] = field(default_factory=lambda: [0.0, 1.5, 3.0, 4.5, 6.0])  # [s]
    offsets: list[list[float]] = field(  # [rad] Δq at each knot (7 per knot)
        default_factory=lambda: [
            [0.0] * N,
            [0.4, -0.3, 0.5, 0.4, -0.6, 0.5, 0.8],
            [-0.3, 0.25, -0.4, -0.3, 0.5, -0.4, -0.6],
            [0.2, 0.3, 0.3, -0.2, 0.4, 0.3, 0.5],
            [0.0] * N,
        ]
    )

    def __post_init__(self):
        if len(self.times) < 2:
            raise ConfigError("times: need at least 2 knots")
        CheckFinite("", "times", self.times)
        if any(b <= a for a, b in zip(self.times, self.times[1:])):
            raise ConfigError(f"times: {self.times} must be strictly increasing")
        CheckLength("", "offsets", self.offsets, len(self.times))
        for i, o in enumerate(self.offsets):
            CheckLength("", f"offsets[{i}]", o, N)
        CheckFinite("", "offsets", self.offsets)


def MakeJointTrajectory(config: JointReferenceConfig, q0: np.ndarray) -> PiecewisePolynomial:
    """Cubic spline with zero end velocities through q₀ + offsets."""
    knots = np.asarray(q0)[:, None] + np.asarray(config.offsets, float).T
    return PiecewisePolynomial.CubicWithContinuousSecondDerivatives(
        np.asarray(config.times, float), knots, np.zeros(N), np.zeros(N)
    )


class JointTrajectoryLaw(LeafSystem):
    """q_d, q̇_d, q̈_d of a PiecewisePolynomial as one vector [q_d; q̇_d; q̈_d] (21), one
    Python calc per time; `JointTrajectorySource` splits it into its named ports."""

    def __init__(self, trajectory: PiecewisePolynomial):
        super().__init__()
        self._q = trajectory
        self._qd = trajectory.derivative(1)
        self._qdd = trajectory.derivative(2)
        self._t_end = trajectory.end_time()
        self._zero = np.zeros(N)
        self.DeclareVectorOutputPort(name="joint_reference", size=3 * N, calc=self._Calc,
                                     prerequisites_of_calc={self.time_ticket()})

    def _Calc(self, context, output):
        time = context.get_time()
        t = min(time, self._t_end)
        moving = time < self._t_end
        value = output.get_mutable_value()
        value[:N] = self._q.value(t)[:, 0]
        value[N:2 * N] = self._qd.value(t)[:, 0] if moving else self._zero
        value[2 * N:] = self._qdd.value(time)[:, 0] if moving else self._zero


class JointTrajectorySource(Diagram):
    """Outputs q_d, q̇_d, q̈_d of a PiecewisePolynomial (module docstring): the law
    (`JointTrajectoryLaw`) and a Demultiplexer giving `desired_state` and
    `desired_acceleration` their ports (C++; a reader costs no Python)."""

    def __init__(self, trajectory: PiecewisePolynomial):
        super().__init__()
        builder = DiagramBuilder()
        law = builder.AddNamedSystem("joint_reference_law", JointTrajectoryLaw(trajectory))
        split = builder.AddNamedSystem("joint_reference_split", Demultiplexer([2 * N, N]))
        builder.Connect(law.get_output_port(), split.get_input_port())
        builder.ExportOutput(split.get_output_port(0), "desired_state")
        builder.ExportOutput(split.get_output_port(1), "desired_acceleration")
        builder.BuildInto(self)
        self.set_name("joint_reference")
