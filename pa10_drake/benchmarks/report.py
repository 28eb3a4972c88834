"""The benchmark's conclusions and its markdown report (docs/benchmarks.md)."""

from __future__ import annotations

from pa10_drake.benchmarks.common import (
    _F,
    DEFAULT_PLANT_STEP,
    DEFAULT_SENSOR_PERIOD,
    REACH_TOLERANCE,
    RTF_TARGET,
    RTF_TARGET_MULTIRATE,
    TICK_TARGETS_US,
    RtfTarget,
    _Find,
    _Finite,
    _Nan,
)


def Conclusions(data: dict) -> dict:
    out = {"targets": {}, "rate_sweep": {}}
    tick = data.get("tick_us", {})
    for name, target in TICK_TARGETS_US.items():
        d = tick.get(name, {})
        m = d.get("in_diagram", {}).get("median", _Nan())
        iso = d.get("isolated", {}).get("median", _Nan())
        out["targets"][f"{name}_tick_us"] = {
            "target": target,
            "in_diagram_median": m,
            "isolated_median": iso,
            "met": bool(_Finite(m) and m <= target),
            "met_isolated": bool(_Finite(iso) and iso <= target),
        }
    rtf = data.get("real_time_factor", {})

    def Below(key: str) -> list[str]:
        return sorted(k for k, v in rtf.items()
                      if not (_Finite(v.get(key)) and v[key] >= RtfTarget(v.get("controller"))))

    below = Below("median")
    meds = [v["median"] for v in rtf.values() if _Finite(v.get("median"))]
    out["targets"]["real_time_factor"] = {
        "target": RTF_TARGET,
        "target_multirate": RTF_TARGET_MULTIRATE,
        "met": bool(rtf) and not below,
        "below": below,
        # simulated s / process CPU s: what an unshared core would give
        "experiments_below_cpu": len(Below("cpu_median")),
        "min_median": min(meds) if meds else _Nan(),
        "max_median": max(meds) if meds else _Nan(),
        "experiments_below": len(below),
        "experiments": len(rtf),
    }
    cells = data.get("rate_sweep", [])
    scenario_gains = [c for c in cells if not c.get("paper_gains")]
    conv8 = _Find(scenario_gains, "osc", 8000.0, None, sensor=1.25e-4)
    conv8_slow = _Find(scenario_gains, "osc", 8000.0, None, sensor=DEFAULT_SENSOR_PERIOD)
    conv8_paper = _Find([c for c in cells if c.get("paper_gains")], "osc", 8000.0, None)
    mr = _Find(cells, "multirate_osc", 500.0, 2000.0, DEFAULT_PLANT_STEP)
    mr_same = _Find(cells, "multirate_osc", 500.0, 2000.0, 1.25e-4)
    verdicts = {}
    for label, conv, ref in (
        ("osc_8kHz_vs_multirate_500Hz_default_step", conv8, mr),
        ("osc_8kHz_vs_multirate_500Hz_same_step", conv8, mr_same),
        ("osc_8kHz_sensors_2kHz_vs_multirate_500Hz_same_step", conv8_slow, mr_same),
        ("osc_8kHz_paper_gains_vs_multirate_500Hz_default_step", conv8_paper, mr),
    ):
        if conv is None or ref is None:
            continue
        v = {}
        for key in ("fig4_position_rms_mm", "fig7_force_std_N"):
            a, b = conv.get(key), ref.get(key)
            v[f"{key}_ratio"] = a / b if _Finite(a) and _Finite(b) and b > 0 else _Nan()
        a, b = conv.get("fig7_contact_loss_fraction"), ref.get("fig7_contact_loss_fraction")
        v["fig7_contact_loss"] = [a, b]
        v["reaches"] = bool(
            all(_Finite(r) and r <= REACH_TOLERANCE for k, r in v.items() if k.endswith("ratio"))
            and _Finite(a)
            and _Finite(b)
            and a <= b + 0.01
        )
        verdicts[label] = v
    out["rate_sweep"] = verdicts
    out["rate_sweep"]["criterion"] = (
        f"the 8 kHz conventional OSC 'reaches' the 500 Hz multi-rate OSC when its Fig 4 RMS "
        f"and its Fig 7 force std are at most {REACH_TOLERANCE:.2f}× the multi-rate's and it "
        f"loses contact at most 1 % more of the regulation window"
    )
    return out


def Markdown(data: dict) -> str:
    m = data.get("machine", {})
    L = ["# Benchmark: speed of the PA10 simulation", ""]
    mode = "quick (structure check, not representative)" if data["settings"]["quick"] else "full"
    L += [
        f"Run: **{mode}**, {m.get('date', '')}. Command: `python scripts/benchmark.py"
        f"{' --quick' if data['settings']['quick'] else ''}`.",
        "",
    ]
    L += ["## Machine", "", "| | |", "|---|---|"]
    for k in (
        "cpu",
        "cores",
        "python",
        "drake",
        "numpy",
        "platform",
        "load_average_start",
        "load_average_end",
    ):
        if k in m:
            v = m[k]
            if isinstance(v, list):
                v = " / ".join(f"{x:.2f}" for x in v) + " (1 / 5 / 15 min)"
            L.append(f"| {k} | {v} |")
    code = data.get("code", {})
    if code:
        L.append(
            f"| code measured | {code['package']}, {code['files']} files, sha256 "
            f"{code['sha256']}…, newest {code['newest_file']} |"
        )
    L += [
        "",
        "Timings are wall-clock on a shared 2-core machine with other simulations "
        "running: medians are meaningful to ~±20 %, p99 and real-time factors less so.",
        "",
    ]

    truth = data.get("truth", {})
    if truth and "error" not in truth:
        L += [
            "## The truth robot alone",
            "",
            "The default truth (flexible drives, motor-side friction, sensors) commanded its "
            "gravity torque, no controller, against its bare MultibodyPlant in the same run "
            "(`pa10_drake/benchmarks/truth.py`; target RTF ≥ 5):",
            "",
            "| | RTF | µs per step |",
            "|---|---|---|",
            f"| truth robot (`MakeRobot`) | {truth['rtf']:.2f} | {truth['us_per_step']:.1f} |",
            f"| its MultibodyPlant alone | {truth['plant_only_rtf']:.2f} | "
            f"{truth['plant_only_us_per_step']:.1f} |",
            "",
        ]
    c = data.get("conclusions", {})
    t = c.get("targets", {})
    if t:
        L += ["## Targets", "", "| target | measured | met |", "|---|---|---|"]
        for name in TICK_TARGETS_US:
            d = t.get(f"{name}_tick_us")
            if d:
                L.append(
                    f"| {name} tick ≤ {d['target']:.0f} µs | in diagram "
                    f"{_F(d['in_diagram_median'])} µs, isolated "
                    f"{_F(d['isolated_median'])} µs | "
                    f"{'yes' if d['met'] else 'no'} |"
                )
        r = t.get("real_time_factor")
        if r:
            L.append(
                f"| every paper experiment RTF ≥ {r['target']:.0f} (multi-rate ≥ "
                f"{r.get('target_multirate', r['target']):.0f}) | medians "
                f"{_F(r['min_median'], '{:.2f}')} … {_F(r['max_median'], '{:.2f}')}; "
                f"{r['experiments_below']} of {r['experiments']} below "
                f"({r.get('experiments_below_cpu', '–')} on CPU time) | "
                f"{'yes' if r['met'] else 'no'} |"
            )
        L.append("")

    rtf = data.get("real_time_factor", {})
    if rtf:
        L += [
            "## Real-time factor (simulated s / wall s)",
            "",
            f"{data['settings']['rtf_runs']} run(s) each of min(scenario duration, "
            f"{data['settings']['rtf_cap']:g} s); build excluded.",
            "",
            "'CPU' = simulated s / process CPU s: what the machine would give were it not shared.",
            "",
            "| experiment | controller | plant step [s] | simulated [s] | median | min | "
            "max | CPU median | runs | status |",
            "|---|---|---|---|---|---|---|---|---|---|",
        ]
        for label, e in rtf.items():
            status = ", ".join(sorted(set(e.get("status", [])))) or e.get("error", "")
            L.append(
                f"| {label} | {e.get('controller', '')} | {e.get('plant_step_s', '')} | "
                f"{_F(e.get('duration_s'), '{:g}')} | {_F(e.get('median'), '{:.2f}')} | "
                f"{_F(e.get('min'), '{:.2f}')} | {_F(e.get('max'), '{:.2f}')} | "
                f"{_F(e.get('cpu_median'), '{:.2f}')} | {e.get('runs', 0)} | {status} |"
            )
        L.append("")

    for key, title in (
        ("tick_us", "Tick cost per update [µs]"),
        ("tick_us_contact", "Tick cost in Fig 7 contact [µs]"),
    ):
        tick = data.get(key, {})
        if not tick:
            continue
        L += [
            f"## {title}",
            "",
            "In diagram: wall time, inclusive of the Python outputs the update's port "
            "evaluations trigger (self = exclusive; CPU = thread CPU time). Isolated: "
            "fixed inputs from the end of the in-diagram run, hot caches; 'dispatch' adds "
            "Drake's event dispatch and SetTime; 'cold' flushes the caches (32 MB "
            "rewritten) before each call, as the running diagram does.",
            "",
            "| system | scenario | in-diagram median | p99 | self | CPU | n | "
            "isolated median | p99 | with dispatch | cold | target |",
            "|---|---|---|---|---|---|---|---|---|---|---|---|",
        ]
        for name, e in tick.items():
            d, i = e.get("in_diagram", {}), e.get("isolated", {})
            target = TICK_TARGETS_US.get(name)
            L.append(
                f"| {name} | {e.get('scenario', e.get('error', ''))} | "
                f"{_F(d.get('median'))} | {_F(d.get('p99'))} | "
                f"{_F(d.get('self_median'))} | {_F(d.get('cpu_median'))} | "
                f"{d.get('n', 0)} | {_F(i.get('median'))} | "
                f"{_F(i.get('p99'))} | {_F(i.get('with_dispatch_median'))} | "
                f"{_F(i.get('cold_median'))} | {'≤ %.0f' % target if target else ''} |"
            )
        L.append("")
    if data.get("tick_us", {}).get("reference"):
        L += [
            "`reference` is one output calc of the task reference source; a controller "
            "tick evaluates six of them (`task_frame` is cached).",
            "",
        ]

    floor = data.get("floor_us", {})
    if floor:
        L += [
            "## Floor: bare calls a tick cannot avoid [µs]",
            "",
            "Drake calls 'cold' (right after SetPositions/SetVelocities: kinematics "
            "recomputed); 'warm' with position and velocity kinematics already cached.",
            "",
            "| call | median | p99 | warm median |",
            "|---|---|---|---|",
        ]
        for name, e in floor.items():
            L.append(
                f"| {name} | {_F(e.get('median'), '{:.2f}')} | "
                f"{_F(e.get('p99'), '{:.2f}')} | {_F(e.get('warm_median'), '{:.2f}')} |"
            )
        L.append("")

    cells = data.get("rate_sweep", [])
    if cells:
        L += [
            "## Rate sweep (default truth)",
            "",
            "Fig 4: tool-tip position error over the whole run; Fig 7: force along x over "
            "the regulation window (contact + ramp + settle → end); a small std with a "
            "large contact-loss fraction means the tool was mostly off the wall. Plant step "
            "and sensor periods = min(5e-4 s, fastest controller period) unless noted.",
            "",
            "| controller | outer [Hz] | inner [Hz] | plant step [s] | sensors [s] | "
            "Fig 4 RMS [mm] | Fig 4 max [mm] | Fig 7 std [N] | Fig 7 contact loss | "
            "RTF | CPU RTF | note |",
            "|---|---|---|---|---|---|---|---|---|---|---|---|",
        ]
        for r in cells:
            status = [r.get(f"{k}_status") for k in ("fig4", "fig7")]
            bad = [s for s in status if s and s != "ok"]
            note = r.get("note", "") + (f" ({', '.join(bad)})" if bad else "")
            L.append(
                f"| {r['controller']} | {r['outer_hz']:g} | "
                f"{'' if r['inner_hz'] is None else format(r['inner_hz'], 'g')} | "
                f"{r['plant_step_s']:g} | {r['sensor_period_s']:g} | "
                f"{_F(r['fig4_position_rms_mm'], '{:.3f}')} | "
                f"{_F(r['fig4_position_max_mm'], '{:.3f}')} | "
                f"{_F(r['fig7_force_std_N'], '{:.3f}')} | "
                f"{_F(r['fig7_contact_loss_fraction'], '{:.3f}')} | "
                f"{_F(r['real_time_factor'], '{:.2f}')} | "
                f"{_F(r.get('cpu_real_time_factor'), '{:.2f}')} | {note} |"
            )
        L.append("")
        rs = c.get("rate_sweep", {})
        if rs:
            L += [
                "**Does the conventional OSC at 8 kHz reach the multi-rate OSC at 500 Hz "
                "outer?** " + rs.get("criterion", "") + ".",
                "",
            ]
            for label, v in rs.items():
                if not isinstance(v, dict):
                    continue
                loss = v.get("fig7_contact_loss", [None, None])
                L.append(
                    f"- {label}: Fig 4 RMS ratio "
                    f"{_F(v.get('fig4_position_rms_mm_ratio'), '{:.2f}')}, Fig 7 std "
                    f"ratio {_F(v.get('fig7_force_std_N_ratio'), '{:.2f}')}, contact "
                    f"loss {_F(loss[0], '{:.2f}')} vs {_F(loss[1], '{:.2f}')} → "
                    f"**{'reaches' if v['reaches'] else 'does not reach'}**"
                )
            L.append("")

    abl = data.get("ablation", [])
    if abl:
        L += [
            "## Ablation: the multi-rate Fig 4 run with one part removed",
            "",
            f"{data['settings']['ablation_duration']:g} s simulated each; 'saved' = CPU µs "
            "per simulated ms below the default.",
            "",
            "| variant | RTF | CPU RTF | CPU µs / sim ms saved | status |",
            "|---|---|---|---|---|",
        ]
        for r in abl:
            L.append(
                f"| {r['variant']} | {_F(r.get('real_time_factor'), '{:.2f}')} | "
                f"{_F(r.get('cpu_real_time_factor'), '{:.2f}')} | "
                f"{_F(r.get('cpu_us_per_sim_ms_saved'), '{:.0f}')} | "
                f"{r.get('status', r.get('error', ''))} |"
            )
        L.append("")

    acc = data.get("profile", {}).get("accounting", {})
    if acc:
        L += [
            "## Where the time goes: one multi-rate Fig 4 run",
            "",
            f"Instrumented run of {acc['simulated_s']:.2f} simulated s: "
            f"{acc['wall_us_per_sim_ms']:.0f} µs of wall time and "
            f"{acc['cpu_us_per_sim_ms']:.0f} µs of CPU time per simulated ms (the rest of "
            f"the wall time the process was descheduled). Of the CPU time, "
            f"{acc['python_us_per_sim_ms']:.0f} µs is in the project's Python methods "
            f"(exclusive CPU times, below) and {acc['rest_us_per_sim_ms']:.0f} µs "
            f"elsewhere ({acc['rest_note']}; "
            f"{acc['instrumented_calls_per_s']:.0f} instrumented calls per simulated s).",
            "",
            "| method | calls / s | median [µs] | µs per simulated ms | share of CPU |",
            "|---|---|---|---|---|",
        ]
        for r in acc["methods"][:18]:
            L.append(
                f"| {r['method']} | {r['calls_per_s']:.0f} | {r['median_us']:.1f} | "
                f"{r['us_per_sim_ms']:.1f} | {100 * r['share_of_cpu']:.1f} % |"
            )
        L.append("")
    prof = data.get("profile", {})
    if prof.get("top_self"):
        L += [
            f"Sampling profile ({prof['tool']}, {prof['simulated_s']:g} s simulated in "
            f"{prof['wall_s']:.1f} s wall; the profiler's per-call hook inflates small "
            "Python calls, so read shares, not µs): top self times",
            "",
            "| function | self [s] | share |",
            "|---|---|---|",
        ]
        for r in prof["top_self"][:15]:
            L.append(f"| `{r['function']}` | {r['self_s']:.3f} | {100 * r['share']:.1f} % |")
        L.append("")
    return "\n".join(L) + "\n"
