"""`simulation.logs.AddLogs`: every signal in one sink reads back as its own logger would."""

import numpy as np
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import LogVectorOutput, TrajectorySource
from pydrake.trajectories import PiecewisePolynomial

from pa10_drake.simulation.logs import AddLogs


def test_one_sink_reads_back_each_signal_as_its_own_logger():
    """Two signals of different sizes, logged every 0.01 s both ways over 0.105 s: the same
    sample times and values (a ramp and a parabola: every sample differs)."""
    builder = DiagramBuilder()
    times = [0.0, 1.0]
    ramp = builder.AddSystem(TrajectorySource(PiecewisePolynomial.FirstOrderHold(
        times, np.array([[0.0, 1.0], [2.0, -3.0]]))))
    parabola = builder.AddSystem(TrajectorySource(PiecewisePolynomial.CubicShapePreserving(
        [0.0, 0.5, 1.0], np.array([[0.0, 0.25, 1.0], [1.0, 0.75, 0.0], [5.0, 5.0, 5.0]]))))
    ports = {"ramp": ramp.get_output_port(), "parabola": parabola.get_output_port()}
    own = {name: LogVectorOutput(port, builder, 0.01) for name, port in ports.items()}
    logs = AddLogs(builder, ports, 0.01)
    diagram = builder.Build()
    simulator = Simulator(diagram)
    simulator.AdvanceTo(0.105)
    context = simulator.get_context()
    for name in ports:
        expected, got = own[name].FindLog(context), logs[name].FindLog(context)
        assert got.num_samples() == expected.num_samples() == 11
        np.testing.assert_array_equal(got.sample_times(), expected.sample_times())
        np.testing.assert_array_equal(got.data(), expected.data())
    assert logs["ramp"].FindLog(context).data().shape == (2, 11)
    assert logs["parabola"].FindLog(context).data().shape == (3, 11)
