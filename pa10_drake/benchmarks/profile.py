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
    t0 = time.perf_counter()
    if tool == "pyinstrument":
        profiler = Profiler(interval=2e-4)
        profiler.start()
        simulator.Initialize()
        simulator.AdvanceTo(opts.profile_duration)
        profiler.stop()
        wall = time.perf_counter() - t0
        top, text = _PyinstrumentTop(profiler.last_session, "Profile")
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
    for row in top:
        row["share"] = row["self_s"] / wall
    log(f"profile ({tool}): {opts.profile_duration} s simulated in {wall:.1f} s")
    return {
        "tool": tool,
        "scenario": "fig4_line/multirate",
        "simulated_s": opts.profile_duration,
        "wall_s": wall,
        "top_self": top,
        "text": text,
    }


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
