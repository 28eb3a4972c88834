"""Per-tick costs of every sampled system, in the diagram and isolated, and the floor: the bare
pydrake / NumPy calls a tick cannot avoid."""

from __future__ import annotations

import inspect

import numpy as np

from pa10_drake.benchmarks.common import (
    Load,
    Options,
    _Err,
    _Nan,
    _Simulate,
)


def _SystemClasses() -> dict:
    """name → (class, [update method names]) of the systems whose tick is reported."""
    from pa10_drake.control.computed_torque import ComputedTorqueController
    from pa10_drake.control.joint_pid import JointPidController
    from pa10_drake.control.multirate_osc import InnerVelocityLoop, OuterOsc
    from pa10_drake.control.osc import OperationalSpaceController
    from pa10_drake.references.task import TaskReferenceLaw
    from pa10_drake.truth.plant_rate import PlantRateTruth

    return {
        "outer_osc": (OuterOsc, ["_Update"]),
        "inner_loop": (InnerVelocityLoop, ["_Update"]),
        "conventional_osc": (OperationalSpaceController, ["_Update"]),
        # the plant-rate truth's one update: drive units, motor encoders and the F/T sample
        "drive_units": (PlantRateTruth, ["_Update"]),
        # inside it, the F/T sensor's own read: the plant's reaction forces (its arithmetic
        # is in the update's one compiled call)
        "ft_sensor": (PlantRateTruth, ["_WeldReaction"]),
        "reference": (TaskReferenceLaw, ["_CalcReference"]),
        "computed_torque": (ComputedTorqueController, ["_Update"]),
        "joint_pid": (JointPidController, ["_Update"]),
    }


_EVENT_PREFIXES = ("_Update", "_Calc", "_Check", "_Publish", "_Initialize")


def _AccountingTargets() -> dict:
    """'Class.method' → [(class, method)] for every event / output method of every
    pa10_drake LeafSystem (the accounting of where a run's Python time goes)."""
    from pydrake.systems.framework import LeafSystem

    import pa10_drake.control.computed_torque  # noqa: F401  (register the subclasses)
    import pa10_drake.control.joint_pid  # noqa: F401
    import pa10_drake.control.multirate_osc  # noqa: F401
    import pa10_drake.control.osc  # noqa: F401
    import pa10_drake.references.joint  # noqa: F401
    import pa10_drake.references.task  # noqa: F401
    import pa10_drake.simulation.diagram  # noqa: F401
    import pa10_drake.simulation.safety  # noqa: F401
    import pa10_drake.truth.friction  # noqa: F401
    import pa10_drake.truth.joint_friction  # noqa: F401
    import pa10_drake.truth.plant_rate  # noqa: F401
    import pa10_drake.truth.sensors  # noqa: F401

    targets = {}
    stack = list(LeafSystem.__subclasses__())
    seen = set()
    while stack:
        cls = stack.pop()
        if cls in seen:
            continue
        seen.add(cls)
        stack.extend(cls.__subclasses__())
        if not cls.__module__.startswith("pa10_drake"):
            continue
        for attr, f in vars(cls).items():
            if attr.startswith(_EVENT_PREFIXES) and inspect.isfunction(f):
                targets[f"{cls.__name__}.{attr}"] = [(cls, attr)]
    return targets


def _FindSystems(system, cls) -> list:
    """Every subsystem (recursively) that is an instance of cls."""
    from pydrake.systems.framework import Diagram

    found = []
    if isinstance(system, cls):
        found.append(system)
    if isinstance(system, Diagram):
        for sub in system.GetSystems():
            found.extend(_FindSystems(sub, cls))
    return found


def _StandaloneContext(system, root_context):
    """A context of `system` alone: inputs fixed to, and time/state copied from, its
    values in the running diagram."""
    from pydrake.systems.framework import PortDataType

    sub = system.GetMyContextFromRoot(root_context)
    ctx = system.CreateDefaultContext()
    for i in range(system.num_input_ports()):
        port = system.get_input_port(i)
        if not port.HasValue(sub):
            continue  # an optional input left unconnected stays so
        if port.get_data_type() == PortDataType.kVectorValued:
            port.FixValue(ctx, np.array(port.Eval(sub), copy=True))
        else:
            port.FixValue(ctx, port.EvalAbstract(sub).Clone())
    ctx.SetTimeStateAndParametersFrom(sub)
    return ctx


def _Keys(systems: dict, name: str) -> list[str]:
    cls, methods = systems[name]
    return [f"{cls.__name__}.{m}" for m in methods]


def _Samples(recorder, keys: list[str], kind: str) -> list[int]:
    out = []
    for key in keys:
        out += recorder.Get(key, kind)
    return out


def _InDiagram(recorder, keys: list[str]) -> dict:
    from pa10_drake.benchmarks.instrument import Summarize

    out = Summarize(_Samples(recorder, keys, "wall"))
    out["self_median"] = Summarize(_Samples(recorder, keys, "wall_self"))["median"]
    out["cpu_median"] = Summarize(_Samples(recorder, keys, "cpu"))["median"]
    return out


# A buffer larger than the L2 cache, rewritten before each "cold" isolated call: the
# in-diagram ticks run with caches full of the plant's and the other systems' data (and of
# other processes'), which this reproduces (measured: 147 µs hot → 287 µs, = in diagram).
_POLLUTE_BYTES = 32 * 2**20


def _Isolated(
    system, root, recorder, keys: list[str], n: int, n_cold: int, output_ports=None
) -> dict:
    """Times the system's unique periodic update (or the given output ports) alone."""
    from pa10_drake.benchmarks.instrument import Summarize, TimeCalls

    ctx = _StandaloneContext(system, root)
    t = ctx.get_time()
    if output_ports is None:
        call = lambda: system.EvalUniquePeriodicDiscreteUpdate(ctx)  # noqa: E731
    else:
        ports = [system.GetOutputPort(p) for p in output_ports if system.HasOutputPort(p)]
        call = lambda: [p.Eval(ctx) for p in ports]  # noqa: E731

    def Fresh(k):
        ctx.SetTime(t + 1e-9 * (1 + k % 2))

    recorder.Clear()
    dispatch = TimeCalls(call, n, setup=Fresh)
    out = Summarize(_Samples(recorder, keys, "wall"))
    out["cpu_median"] = Summarize(_Samples(recorder, keys, "cpu"))["median"]
    out["with_dispatch_median"] = Summarize(dispatch)["median"]
    if output_ports is not None:
        out["calcs_per_call"] = len(_Samples(recorder, keys, "wall")) / max(n, 1)
    buffer = np.zeros(_POLLUTE_BYTES // 8)

    def Cold(k):
        buffer[:] += 1.0
        Fresh(k)

    recorder.Clear()
    TimeCalls(call, n_cold, setup=Cold)
    out["cold_median"] = Summarize(_Samples(recorder, keys, "wall"))["median"]
    out["n_cold"] = n_cold
    recorder.Clear()
    return out


# Which run supplies which system (label, scenario file, scenario name).
TICK_RUNS = (
    (
        "fig4_line/multirate",
        "fig4_line",
        "multirate",
        ("outer_osc", "inner_loop", "drive_units", "ft_sensor", "reference"),
    ),
    ("fig4_line/conventional", "fig4_line", "conventional", ("conventional_osc",)),
    (
        "fig3c_joint_tracking/computed_torque",
        "fig3c_joint_tracking",
        "computed_torque",
        ("computed_torque",),
    ),
    ("fig3c_joint_tracking/ijc", "fig3c_joint_tracking", "ijc", ("joint_pid",)),
)


CONTACT_TICK_RUNS = (
    (
        "fig7_force/multirate_1N",
        "fig7_force",
        "multirate_1N",
        ("outer_osc", "inner_loop", "ft_sensor", "reference"),
    ),
    ("fig7_force/conventional_1N", "fig7_force", "conventional_1N", ("conventional_osc",)),
)


def _Accounting(recorder, simulated: float, wall: float, cpu: float) -> dict:
    """Exclusive CPU time of every instrumented method per simulated ms (CPU time, so the
    time the process spends descheduled on a busy machine is left out)."""
    rows = []
    total = 0.0
    for key in recorder.names():
        ex = recorder.Get(key, "cpu_self")
        if not ex:
            continue
        s = sum(ex) * 1e-9
        total += s
        rows.append(
            {
                "method": key,
                "calls_per_s": len(ex) / simulated,
                "median_us": float(np.median(ex)) * 1e-3,
                "us_per_sim_ms": s / simulated * 1e3,
                "share_of_cpu": s / cpu,
            }
        )
    rows.sort(key=lambda r: -r["us_per_sim_ms"])
    n_calls = sum(len(recorder.Get(k, "cpu_self")) for k in recorder.names())
    return {
        "simulated_s": simulated,
        "wall_s": wall,
        "cpu_s": cpu,
        "wall_us_per_sim_ms": wall / simulated * 1e3,
        "cpu_us_per_sim_ms": cpu / simulated * 1e3,
        "python_us_per_sim_ms": total / simulated * 1e3,
        "rest_us_per_sim_ms": (cpu - total) / simulated * 1e3,
        "instrumented_calls_per_s": n_calls / simulated,
        "rest_note": "Drake's own work: plant step (SAP), C++ systems, loggers, port "
        "traffic, event dispatch, plus ~1 µs of timing wrapper per "
        "instrumented call",
        "methods": rows,
    }


def TickCosts(opts: Options, log) -> dict:
    from pa10_drake.benchmarks.instrument import InstrumentMethods

    systems = _SystemClasses()
    targets = _AccountingTargets()
    for name, (cls, methods) in systems.items():
        for m in methods:
            targets.setdefault(f"{cls.__name__}.{m}", [(cls, m)])
    tick = {name: {"in_diagram": {}, "isolated": {}} for name in systems}
    contact = {}
    accounting = {}
    runs = [(r, opts.tick_duration, tick) for r in TICK_RUNS]
    if opts.contact_tick_duration > 0:
        runs += [(r, opts.contact_tick_duration, contact) for r in CONTACT_TICK_RUNS]
    for (label, stem, name, owned), duration, table in runs:
        try:
            with InstrumentMethods(targets, cpu_clock=True) as recorder:
                scenario = Load(stem, name)
                station, root, wall, cpu = _Simulate(scenario, duration)
                simulated = root.get_time()
                if label == "fig4_line/multirate" and table is tick:
                    accounting = _Accounting(recorder, simulated, wall, cpu)
                for sysname in owned:  # every in-diagram figure before any isolated run
                    entry = table.setdefault(sysname, {})
                    entry["scenario"] = label
                    entry["in_diagram"] = _InDiagram(recorder, _Keys(systems, sysname))
                for sysname in owned:
                    cls, _ = systems[sysname]
                    keys = _Keys(systems, sysname)
                    entry = table[sysname]
                    instances = _FindSystems(station.diagram, cls)
                    if not instances:
                        raise RuntimeError(f"no {cls.__name__} in {label}")
                    ports = ("task_reference",) if sysname == "reference" else None
                    entry["isolated"] = _Isolated(
                        instances[0],
                        root,
                        recorder,
                        keys,
                        opts.isolated_calls,
                        opts.cold_calls,
                        ports,
                    )
                    entry["isolated"]["snapshot_time_s"] = float(simulated)
                    log(
                        f"tick {sysname:16s} {label:38s} in-diagram "
                        f"{entry['in_diagram']['median']:7.1f} µs  isolated "
                        f"{entry['isolated']['median']:7.1f} µs"
                    )
        except Exception as e:
            log(f"tick run {label} failed: {_Err(e)}")
            for sysname in owned:
                entry = table.setdefault(sysname, {})
                entry.setdefault("in_diagram", {})
                entry.setdefault("isolated", {})
                entry["error"] = _Err(e)
    for table in (tick, contact):
        for entry in table.values():
            for mode in ("in_diagram", "isolated"):
                for k in ("median", "p99", "n"):
                    entry[mode].setdefault(k, _Nan() if k != "n" else 0)
    return {"tick_us": tick, "tick_us_contact": contact, "accounting": accounting}


def FloorCosts(opts: Options) -> dict:
    from pydrake.multibody.tree import JacobianWrtVariable
    from pydrake.systems.framework import LeafSystem

    from pa10_drake.benchmarks.instrument import Summarize, TimeCalls, WrapperOverheadNs
    from pa10_drake.control import opspace
    from pa10_drake.model import rigid_body
    from pa10_drake.model.identified_model import IdentifiedModel, IdentifiedModelConfig

    n = opts.floor_calls
    model = IdentifiedModel(IdentifiedModelConfig())
    plant, ctx = model.plant, model.context
    tip, world = plant.GetFrameByName("tool_tip"), plant.world_frame()
    link7 = plant.GetBodyByName("link7")
    kV = JacobianWrtVariable.kV
    zero3 = np.zeros(3)
    q0 = np.array([0.0, 0.35, 0.0, 1.75, 0.0, -0.53, 0.0])
    v0 = np.array([0.02, -0.05, 0.03, 0.08, -0.02, 0.04, 0.01])

    def Fresh(k):  # invalidates every kinematics cache entry
        model.SetState(q0 + 1e-9 * (k % 2), v0)

    def Warm(k):  # fresh state, position and velocity kinematics already computed
        Fresh(k)
        plant.EvalBodySpatialVelocityInWorld(ctx, link7)

    drake_calls = {
        "CalcMassMatrix": lambda: plant.CalcMassMatrix(ctx),
        "CalcBiasTerm": lambda: plant.CalcBiasTerm(ctx),
        "CalcGravityGeneralizedForces": lambda: plant.CalcGravityGeneralizedForces(ctx),
        "CalcJacobianSpatialVelocity": lambda: plant.CalcJacobianSpatialVelocity(
            ctx, kV, tip, zero3, world, world
        ),
        "CalcBiasSpatialAcceleration": lambda: plant.CalcBiasSpatialAcceleration(
            ctx, kV, tip, zero3, world, world
        ),
    }
    out = {}
    for name, call in drake_calls.items():
        out[name] = Summarize(TimeCalls(call, n, setup=Fresh))
        out[name]["warm_median"] = Summarize(TimeCalls(call, n, setup=Warm))["median"]
    out["SetPositions+SetVelocities"] = Summarize(TimeCalls(lambda: model.SetState(q0, v0), n))
    out["kinematics (position+velocity)"] = Summarize(
        TimeCalls(lambda: plant.EvalBodySpatialVelocityInWorld(ctx, link7), n, setup=Fresh)
    )
    out["CalcPoseInWorld (tool_tip)"] = Summarize(
        TimeCalls(lambda: tip.CalcPoseInWorld(ctx), n, setup=Fresh)
    )

    mq = model.Evaluate(q0, v0)
    A, J = mq.A, mq.J
    L = np.linalg.cholesky(A)
    Y = np.linalg.solve(L, J.T)
    config = opspace.TaskSpaceInertiaConfig()
    out["np.linalg.cholesky 7x7"] = Summarize(TimeCalls(lambda: np.linalg.cholesky(A), n))
    out["two np.linalg.solve"] = Summarize(
        TimeCalls(lambda: np.linalg.solve(L.T, np.linalg.solve(L, J.T)), n)
    )
    out["opspace.OpspaceTerms"] = Summarize(
        TimeCalls(lambda: opspace.OpspaceTerms(A, J, mq.C, mq.g, mq.Jdot_v,
                                               config.singular_threshold, config.damping), n)
    )
    # Beside the floor: the model the ticks use (compiled, called from Python) and Drake's.
    chain = model.chain[0]
    out["rigid_body.Evaluate"] = Summarize(
        TimeCalls(lambda: rigid_body.Evaluate(chain, q0, v0), n))
    out["IdentifiedModel.Evaluate"] = Summarize(
        TimeCalls(lambda: model.Evaluate(q0, v0), n))
    out["np.linalg.inv 7x7"] = Summarize(TimeCalls(lambda: np.linalg.inv(A), n))
    Lambda_inv = Y.T @ Y
    out["np.linalg.eigh 6x6"] = Summarize(TimeCalls(lambda: np.linalg.eigh(Lambda_inv), n))
    a3, b3 = np.array([0.1, 0.2, 0.3]), np.array([-0.3, 0.5, 0.7])
    out["np.cross 3"] = Summarize(TimeCalls(lambda: np.cross(a3, b3), n))
    x6 = np.linspace(-1, 1, 6)
    out["np.clip 6"] = Summarize(TimeCalls(lambda: np.clip(x6, -0.5, 0.5), n))

    class _Empty(LeafSystem):
        def __init__(self):
            super().__init__()
            self.DeclareDiscreteState(1)
            self.DeclarePeriodicDiscreteUpdateEvent(
                period_sec=1e-3, offset_sec=0.0, update=self._Update
            )

        def _Update(self, context, discrete_state):
            pass

    empty = _Empty()
    ectx = empty.CreateDefaultContext()
    out["empty update dispatch (+SetTime)"] = Summarize(
        TimeCalls(
            lambda: empty.EvalUniquePeriodicDiscreteUpdate(ectx),
            n,
            setup=lambda k: ectx.SetTime(1e-9 * (1 + k % 2)),
        )
    )
    for label, cpu_clock in (
        ("instrument wrapper overhead", False),
        ("instrument wrapper overhead (with CPU clock)", True),
    ):
        out[label] = {
            "median": WrapperOverheadNs(max(n, 2000), cpu_clock) * 1e-3,
            "p99": _Nan(),
            "n": max(n, 2000),
        }
    return out
