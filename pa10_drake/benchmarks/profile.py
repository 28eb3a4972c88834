"""Where the time of one multi-rate Fig 4 run goes: the instrumented accounting and a sampling
profile."""

from __future__ import annotations

import io
import time
from pathlib import Path

from pa10_drake.benchmarks.common import Load, Options


def Profile(opts: Options, log) -> dict:
    """A sampling profile of one multi-rate Fig 4 run (simulation only, build excluded)."""
    from pydrake.systems.analysis import Simulator

    from pa10_drake.simulation.diagram import MakeDiagram
    from pa10_drake.truth.robot import SetRobotInitialState

    scenario = Load("fig4_line", "multirate")
    station = MakeDiagram(scenario)
    simulator = Simulator(station.diagram)
    root = simulator.get_mutable_context()
    SetRobotInitialState(station.plant, station.instance, root, scenario.robot)
    try:
        from pyinstrument import Profiler

        tool = "pyinstrument"
    except ImportError:
        tool = "cProfile"
    t0, c0 = time.perf_counter(), time.process_time()
    categories = None
    if tool == "pyinstrument":
        from pyinstrument.stack_sampler import get_stack_sampler

        # the thread's CPU clock: a loaded machine's descheduled time is not sampled
        get_stack_sampler().timer_func = time.thread_time
        try:
            profiler = Profiler(interval=1e-4)
            profiler.start()
            simulator.Initialize()
            simulator.AdvanceTo(opts.profile_duration)
            profiler.stop()
        finally:
            get_stack_sampler().timer_func = None
        wall = time.perf_counter() - t0
        top, text = _PyinstrumentTop(profiler.last_session, "Profile")
        categories = PerSimulatedMs(profiler.last_session, opts.profile_duration)
    else:
        import cProfile
        import pstats

        profiler = cProfile.Profile()
        profiler.enable()
        simulator.Initialize()
        simulator.AdvanceTo(opts.profile_duration)
        profiler.disable()
        wall = time.perf_counter() - t0
        stats = pstats.Stats(profiler)
        top = [
            {"function": f"{Path(f).name}:{line}({fn})", "self_s": tt, "calls": nc}
            for (f, line, fn), (cc, nc, tt, ct, callers) in stats.stats.items()
        ]
        top.sort(key=lambda r: -r["self_s"])
        top = top[:30]
        buf = io.StringIO()
        pstats.Stats(profiler, stream=buf).sort_stats("tottime").print_stats(30)
        text = buf.getvalue()
    cpu = time.process_time() - c0
    clock = cpu if tool == "pyinstrument" else wall
    for row in top:
        row["share"] = row["self_s"] / clock
    log(f"profile ({tool}): {opts.profile_duration} s simulated in {wall:.1f} s")
    out = {
        "tool": tool,
        "clock": "thread CPU time" if tool == "pyinstrument" else "wall",
        "scenario": "fig4_line/multirate",
        "simulated_s": opts.profile_duration,
        "wall_s": wall,
        "cpu_s": cpu,
        "top_self": top,
        "text": text,
    }
    if categories is not None:
        out["per_simulated_ms_us"] = categories
    return out


DRAKE_STEP = "Drake's step (plant, SAP, dispatch, C++ systems, loggers, ports)"
CONTROLLERS = "controller loops"
LINK_ESTIMATE = "link-side estimate (a separate system)"
TRUTH = "drive units, encoders, F/T (the truth at the plant step)"
SERVICES = "references, safety, logging"


def Category(file_path: str, class_name: str, current: str) -> str:
    """The docs/benchmarks.md category of a profiled frame: the project file deepest in the
    stack decides (a Drake call made from a project method counts for that method); frames
    outside pa10_drake keep their caller's."""
    f = (file_path or "").replace("\\", "/")
    if "/pa10_drake/" not in f:
        return current
    rel = f.split("/pa10_drake/")[-1]
    if rel.startswith("control/link_estimate"):
        return LINK_ESTIMATE
    if rel.startswith("control/"):
        return CONTROLLERS
    if class_name == "ContactWrench":  # the logged contact-wrench truth (a system before 25)
        return SERVICES
    if rel.startswith("truth/"):
        return TRUTH
    if rel.startswith("references/") or rel.endswith(("safety.py", "logs.py")):
        return SERVICES
    return current


def PerSimulatedMs(session, simulated_s: float) -> dict:
    """µs of profiled time per simulated ms in each `Category`."""
    totals: dict[str, float] = {}

    def Walk(frame, current):
        cat = Category(frame.file_path or "", getattr(frame, "class_name", "") or "", current)
        own = frame.time - sum(c.time for c in frame.children)
        totals[cat] = totals.get(cat, 0.0) + own
        for child in frame.children:
            Walk(child, cat)

    root = session.root_frame()
    if root is not None:
        Walk(root, DRAKE_STEP)
    return {k: v / (simulated_s * 1e3) * 1e6 for k, v in totals.items()}


DRAKE_SELF = "Drake C++ inside Simulator.AdvanceTo (plant, SAP, dispatch)"


def _PyinstrumentTop(session, caller: str) -> tuple[list[dict], str]:
    totals: dict[tuple, float] = {}

    def Walk(frame):
        for child in frame.children:
            if child.is_synthetic or child.function == "[self]":
                continue
            key = (child.function, child.file_path_short or "", child.line_no or 0)
            totals[key] = totals.get(key, 0.0) + child.total_self_time
            Walk(child)

    root = session.root_frame()
    if root is not None:
        key = (root.function, root.file_path_short or "", root.line_no or 0)
        totals[key] = root.total_self_time
        Walk(root)
    top = [
        {"function": (DRAKE_SELF if fn == caller else f"{Path(f).name}:{line}({fn})"), "self_s": s}
        for (fn, f, line), s in totals.items()
    ]
    top.sort(key=lambda r: -r["self_s"])
    from pyinstrument.renderers import ConsoleRenderer

    text = ConsoleRenderer(unicode=True, color=False, show_all=False).render(session)
    return top[:30], text
