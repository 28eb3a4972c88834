"""A run's logs: every logged signal in one `VectorLogSink` at `logging.period`, read back by name.

A `VectorLogSink` per signal costs one publish event (its dispatch, its input's evaluation,
the write) per signal per sample; a `Multiplexer` of all of them into one sink costs one
event per sample for the same values, evaluated at the same times from the same context
(docs/benchmarks.md measures it). `AddLogs` returns, per signal, a `LogSlice` that reads its
rows of the one log the way `VectorLogSink.FindLog(context)` reads a whole one:

    logs = AddLogs(builder, {"true_state": port, "actuation": port2}, period)
    log = logs["true_state"].FindLog(root_context)
    log.sample_times(), log.data()            # (samples,), (14, samples)
"""

from __future__ import annotations

from pydrake.systems.primitives import LogVectorOutput, Multiplexer


class SlicedLog:
    """The rows of one signal in the run's `VectorLog` (`sample_times()`, `data()`,
    `num_samples()` as a `VectorLog` has them)."""

    def __init__(self, log, rows: slice):
        self._log = log
        self._rows = rows

    def sample_times(self):
        return self._log.sample_times()

    def data(self):
        return self._log.data()[self._rows]

    def num_samples(self) -> int:
        return self._log.num_samples()


class LogSlice:
    """One logged signal: its rows of the run's one `VectorLogSink`."""

    def __init__(self, sink, rows: slice):
        self.sink = sink
        self.rows = rows

    def FindLog(self, context) -> SlicedLog:
        return SlicedLog(self.sink.FindLog(context), self.rows)

    def FindMutableLog(self, context) -> SlicedLog:
        return SlicedLog(self.sink.FindMutableLog(context), self.rows)


def AddLogs(builder, ports: dict, period: float, name: str = "log") -> dict:
    """Logs every output port of `ports` (name → port) in one sink `name`, every `period`
    seconds (a `Multiplexer` "logged_signals" in front); returns name → `LogSlice`."""
    sizes = [port.size() for port in ports.values()]
    mux = builder.AddNamedSystem("logged_signals", Multiplexer(sizes))
    for i, port in enumerate(ports.values()):
        builder.Connect(port, mux.get_input_port(i))
    sink = LogVectorOutput(mux.get_output_port(), builder, period)
    sink.set_name(name)
    out, start = {}, 0
    for key, size in zip(ports, sizes):
        out[key] = LogSlice(sink, slice(start, start + size))
        start += size
    return out
