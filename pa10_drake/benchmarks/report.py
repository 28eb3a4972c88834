"""The benchmark's conclusions and its markdown report (docs/benchmarks.md)."""

from __future__ import annotations

import numpy as np

from pa10_drake.benchmarks.common import (
    _F,
    DEFAULT_PLANT_STEP,
    DEFAULT_SENSOR_PERIOD,
    REACH_TOLERANCE,
    TICK_TARGETS_US,
    _Find,
    _Finite,
    _Nan,
)
from pa10_drake.benchmarks.side_by_side import EXPERIMENT_FRACTION


def _ExperimentsAgainstMujoco(data: dict) -> dict:
    """Every paper experiment but the `*_ideal` rows against EXPERIMENT_FRACTION × the MuJoCo
    job's free-motion RTF of the same run (wall against wall, CPU against CPU)."""
    rtf = {k: v for k, v in data.get("real_time_factor", {}).items()
           if not k.endswith("_ideal")}
    free = data.get("mujoco", {}).get("free", {})
    wall_ref, cpu_ref = free.get("rtf_median", _Nan()), free.get("cpu_rtf_median", _Nan())
    out = {"target": f"≥ {EXPERIMENT_FRACTION} × the MuJoCo job's free-motion RTF",
           "fraction": EXPERIMENT_FRACTION, "mujoco_free_rtf": wall_ref,
           "mujoco_free_cpu_rtf": cpu_ref, "threshold": EXPERIMENT_FRACTION * wall_ref,
           "threshold_cpu": EXPERIMENT_FRACTION * cpu_ref, "experiments": len(rtf)}
    for key, ref, label in (("median", wall_ref, "below"), ("cpu_median", cpu_ref, "below_cpu")):
        threshold = EXPERIMENT_FRACTION * ref
        out[label] = sorted(k for k, v in rtf.items()
                            if not (_Finite(v.get(key)) and _Finite(threshold)
                                    and v[key] >= threshold))
    meds = [v["median"] for v in rtf.values() if _Finite(v.get("median"))]
    out.update(min_median=min(meds) if meds else _Nan(), max_median=max(meds) if meds else _Nan(),
               experiments_below=len(out["below"]), experiments_below_cpu=len(out["below_cpu"]),
               met=bool(rtf) and _Finite(cpu_ref) and not out["below_cpu"],
               met_wall=bool(rtf) and _Finite(wall_ref) and not out["below"])
    return out


def _RatioCeiling(data: dict) -> dict:
    """The truth alone's RTF over the MuJoCo job's (median CPU RTF of its runs): the ratio a
    run could reach if everything but the truth cost nothing — free (Fig 4) and pressed on
    the wall (Fig 7 in contact)."""
    truth, mj = data.get("truth", {}), data.get("mujoco", {})
    out = {}
    for key, t, job in (("free", truth, "free"), ("contact", truth.get("contact", {}),
                                                   "contact")):
        runs = mj.get(job, {}).get("runs", []) if isinstance(mj.get(job), dict) else []
        rtfs = [r["cpu_rtf"] for r in runs if _Finite(r.get("cpu_rtf"))]
        if t and "rtf" in t and rtfs:
            out[f"{key}_truth_alone"] = t["rtf"] / float(np.median(rtfs))
            out[f"{key}_plant_alone"] = t["plant_only_rtf"] / float(np.median(rtfs))
    return out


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
    out["targets"]["real_time_factor"] = _ExperimentsAgainstMujoco(data)
    mj = data.get("mujoco", {})
    for key, r in mj.get("ratios", {}).items():
        out["targets"][f"mujoco_ratio_{key}"] = {
            "target": r["target"], "wall": r["wall"], "cpu": r["cpu"],
            "met": bool(_Finite(r["cpu"]) and r["cpu"] >= r["target"]),
            "met_wall": bool(_Finite(r["wall"]) and r["wall"] >= r["target"]),
        }
    for key, name in (("study", "study_s"), ("montecarlo", "montecarlo_s")):
        job = data.get(key)
        if job:
            out["targets"][name] = {"target": job.get("target_s"), "wall": job.get("wall_s"),
                                    "cpu": job.get("cpu_s"), "met": bool(job.get("met")),
                                    "quick": bool(job.get("quick"))}
    out["floor"] = _RatioCeiling(data)
    tp = data.get("throughput")
    if tp:
        out["targets"]["throughput_pairs_per_hour"] = {
            "before": tp.get("before", {}).get("pairs_per_hour"),
            "after": tp.get("after", {}).get("pairs_per_hour"),
            "speedup": tp.get("speedup"),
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
    """The report: one named part per section, in reading order."""
    parts = (_Header, _Machine, _Targets, _SideBySide, _BatchJobs, _Truth, _RealTime,
             _Ticks, _Floor, _RateSweep, _Ablation, _Levers, _Accounting, _SamplingProfile)
    L = []
    for part in parts:
        L += part(data)
    return "\n".join(L) + "\n"


def _Header(data: dict) -> list[str]:
    m = data.get("machine", {})
    quick = data["settings"]["quick"]
    mode = "quick (structure check, not representative)" if quick else "full"
    return ["# Benchmark: speed of the PA10 simulation", "",
            f"Run: **{mode}**, {m.get('date', '')}. Command: `python scripts/benchmark.py"
            f"{' --quick' if quick else ''}`.", ""]


def _Machine(data: dict) -> list[str]:
    m = data.get("machine", {})
    L = ["## Machine", "", "| | |", "|---|---|"]
    for k in ("cpu", "cores", "python", "drake", "numpy", "mujoco", "platform",
              "load_average_start", "load_average_end"):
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
    loads = data.get("settings", {}).get("section_load_average", {})
    if loads:
        L.append("| load average at each section's start | " + ", ".join(
            f"{k} {v[0]:.1f}" for k, v in loads.items()) + " |")
    L += [
        "",
        "Wall-clock figures on a shared machine depend on its load (above); the CPU columns "
        "(simulated s / process CPU s) less so. Medians are meaningful to ~±20 % when the "
        "machine is shared, p99 less so.",
        "",
    ]
    return L


def _Targets(data: dict) -> list[str]:
    t = data.get("conclusions", {}).get("targets", {})
    if not t:
        return []
    L = ["## Targets (issue 25)", "", "Judged on CPU time (simulated s / process CPU s); wall "
         "beside it. Load: the 1-minute load average when the section began.", "",
         "| target | measured | met | load |", "|---|---|---|---|"]
    yes = lambda ok: "yes" if ok else "no"  # noqa: E731
    loads = data.get("settings", {}).get("section_load_average", {})
    load = lambda section: _F(loads.get(section, [_Nan()])[0])  # noqa: E731
    for name in TICK_TARGETS_US:
        d = t.get(f"{name}_tick_us")
        if d:
            L.append(f"| {name} tick ≤ {d['target']:.0f} µs | in diagram "
                     f"{_F(d['in_diagram_median'])} µs, isolated {_F(d['isolated_median'])} µs "
                     f"| {yes(d['met'])} | {load('ticks')} |")
    for key, label in (("fig4_multirate", "Fig 4 multi-rate"),
                       ("fig7_1N_multirate", "Fig 7 1 N multi-rate")):
        d = t.get(f"mujoco_ratio_{key}")
        if d:
            L.append(f"| {label} RTF / MuJoCo job's ≥ {d['target']:g} | CPU "
                     f"{_F(d['cpu'], '{:.2f}')}, wall {_F(d['wall'], '{:.2f}')} | "
                     f"{yes(d['met'])} (wall: {yes(d['met_wall'])}) | {load('mujoco')} |")
    r = t.get("real_time_factor")
    if r:
        L.append(f"| every paper experiment (not `*_ideal`) RTF {r['target']} | threshold CPU "
                 f"{_F(r['threshold_cpu'], '{:.2f}')} / wall {_F(r['threshold'], '{:.2f}')}; "
                 f"below: {r['experiments_below_cpu']} of {r['experiments']} on CPU, "
                 f"{r['experiments_below']} on wall | {yes(r['met'])} "
                 f"(wall: {yes(r['met_wall'])}) | {load('rtf')} |")
    for key, label, section in (("study_s", "paper study", "study"),
                                ("montecarlo_s", "Monte-Carlo (2 workers)", "montecarlo")):
        d = t.get(key)
        if d:
            q = " (quick: not the target's job)" if d.get("quick") else ""
            L.append(f"| {label} < {_F(d['target'], '{:.0f}')} s | {_F(d['wall'], '{:.1f}')} s "
                     f"wall, {_F(d['cpu'], '{:.1f}')} s CPU{q} | {yes(d['met'])} "
                     f"| {load(section)} |")
    d = t.get("throughput_pairs_per_hour")
    if d:
        L.append(f"| tuning throughput (pairs per hour, 2 workers) | before "
                 f"{_F(d['before'], '{:.0f}')}, after {_F(d['after'], '{:.0f}')}, ×"
                 f"{_F(d['speedup'], '{:.2f}')} | | {load('throughput')} |")
    return L + [""]


def _SideBySide(data: dict) -> list[str]:
    mj = data.get("mujoco")
    if not mj:
        return []
    L = ["## Side by side with the MuJoCo job", ""]
    if not mj.get("available"):
        return L + [mj.get("note", "mujoco not available"), ""]
    L += [
        f"`pa10_drake/benchmarks/mujoco_job.py` (mujoco {mj['version']}; the arm generated "
        "from models/pa10.urdf, the multi-rate OSC at 500 Hz / 2 kHz in Python), "
        f"{mj['rounds']} round(s) alternating MuJoCo free → Fig 4 multi-rate → MuJoCo contact "
        "→ Fig 7 1 N multi-rate, each a whole run (build excluded).", "",
        "| | MuJoCo job: RTF wall / CPU | project: RTF wall / CPU | ratio wall / CPU "
        "(median of rounds) | target |",
        "|---|---|---|---|---|",
    ]
    for experiment, key, stem, name in (("free", "fig4_multirate", "fig4_line", "multirate"),
                                        ("contact", "fig7_1N_multirate", "fig7_force",
                                         "multirate_1N")):
        m, p, r = mj[experiment], mj["project"][f"{stem}/{name}"], mj["ratios"][key]
        L.append(f"| {experiment} · {stem}/{name} | {_F(m['rtf_median'], '{:.2f}')} / "
                 f"{_F(m['cpu_rtf_median'], '{:.2f}')} | {_F(p['rtf_median'], '{:.2f}')} / "
                 f"{_F(p['cpu_rtf_median'], '{:.2f}')} | {_F(r['wall'], '{:.2f}')} / "
                 f"{_F(r['cpu'], '{:.2f}')} | ≥ {r['target']:g} |")
    L += ["", "| MuJoCo job tick (median) | free | contact |", "|---|---|---|"]
    for tick, label in (("outer_tick_us", "outer (OSC + model) [µs]"),
                        ("inner_tick_us", "inner (PI) [µs]"),
                        ("physics_us_per_step", "physics per step [µs]")):
        L.append(f"| {label} | {_F(mj['free'].get(tick + '_median'))} | "
                 f"{_F(mj['contact'].get(tick + '_median'))} |")
    return L + [""]


def _BatchJobs(data: dict) -> list[str]:
    L = []
    rows = [(k, data[k]) for k in ("study", "montecarlo") if data.get(k)]
    if rows:
        L += ["## Batch jobs", "", "| job | command | wall [s] | CPU [s] | runs | load | "
              "status |", "|---|---|---|---|---|---|---|"]
        for k, d in rows:
            load = d.get("load_average", [_Nan()])[0]
            L.append(f"| {k} | `{d.get('command', '')}` | {_F(d.get('wall_s'))} | "
                     f"{_F(d.get('cpu_s'))} | {d.get('runs', '')} | {_F(load)} | "
                     f"{d.get('error', 'ok')} |")
        L.append("")
    tp = data.get("throughput")
    if tp:
        L += ["## Tuning throughput", "", f"{tp['what']}; {tp['pairs_per_worker']} pair(s) per "
              f"worker. Before: commit {tp['before_commit']} (git archive, PYTHONPATH on the "
              "copy).", "", "| code | pairs | wall [s] | CPU [s] | pairs per hour | statuses | "
              "load |", "|---|---|---|---|---|---|---|"]
        for k in ("before", "after"):
            d = tp.get(k, {})
            if "error" in d or "skipped" in d:
                L.append(f"| {k} | {d.get('error') or d.get('skipped')} | | | | | |")
                continue
            L.append(f"| {k} ({', '.join(d.get('packages', []))}) | {d.get('pairs')} | "
                     f"{_F(d.get('wall_s'))} | {_F(d.get('cpu_s'))} | "
                     f"{_F(d.get('pairs_per_hour'), '{:.0f}')} | "
                     f"{', '.join(d.get('statuses', []))} | "
                     f"{_F(d.get('load_average', [_Nan()])[0])} |")
        L += ["", f"Speed-up after / before: ×{_F(tp.get('speedup'), '{:.2f}')}.", ""]
    return L


def _Truth(data: dict) -> list[str]:
    truth = data.get("truth", {})
    if not truth or "error" in truth:
        return []
    L = [
        "## The truth robot alone",
        "",
        "The default truth (flexible drives, motor-side friction, sensors) commanded its "
        "gravity torque, no controller, against its bare MultibodyPlant in the same run "
        "(`pa10_drake/benchmarks/truth.py`):",
        "",
        "| | RTF | µs per step |",
        "|---|---|---|",
        f"| truth robot (`MakeRobot`) | {truth['rtf']:.2f} | {truth['us_per_step']:.1f} |",
        f"| its MultibodyPlant alone | {truth['plant_only_rtf']:.2f} | "
        f"{truth['plant_only_us_per_step']:.1f} |",
    ]
    contact = truth.get("contact", {})
    if contact and "error" not in contact:
        L += [
            f"| truth robot pressed {contact['push_N']:g} N on the wall | "
            f"{contact['rtf']:.2f} | {contact['us_per_step']:.1f} |",
            f"| its MultibodyPlant alone, pressed | {contact['plant_only_rtf']:.2f} | "
            f"{contact['plant_only_us_per_step']:.1f} |",
            "",
            f"Contact force at the end: {contact['contact_force_N']:.2f} N (truth), "
            f"{contact['plant_only_contact_force_N']:.2f} N (plant alone).",
        ]
    floor = _RatioCeiling(data)
    if floor:
        L += ["", "The ratio to the MuJoCo job (whole job, its Python controller included) that "
              "the truth alone allows, before any controller, reference, safety check or log: "
              + ", ".join(f"{k} {_F(v, '{:.2f}')}" for k, v in floor.items()) + "."]
    return L + [""]


def _RealTime(data: dict) -> list[str]:
    rtf = data.get("real_time_factor", {})
    if not rtf:
        return []
    L = [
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
    return L + [""]


def _Ticks(data: dict) -> list[str]:
    L = []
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
    if data.get("tick_us"):
        L += [
            "`reference`: the task reference's one calc per time (every output at once); "
            "`drive_units`: the plant-rate truth's one update (drive units, motor encoders, "
            "F/T sample); `ft_sensor`: inside it, the read of the plant's reaction forces.",
            "",
        ]
    return L


def _Floor(data: dict) -> list[str]:
    L = []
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

    return L


def _RateSweep(data: dict) -> list[str]:
    L = []
    c = data.get("conclusions", {})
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

    return L


def _Levers(data: dict) -> list[str]:
    rows = data.get("levers", [])
    if not rows:
        return []
    L = ["## Levers: contact model, approximation, logging", "",
         "Each variant a scenario override of the tuning's pair, rounds alternating; process "
         "CPU time of `simulation.runner.Run` (build included, the same in every variant) and "
         "the summary's metrics (`pa10_drake/benchmarks/levers.py`).", "",
         "| round | scenario | variant | CPU [s] | status | force std [mN] | force mean [mN] "
         "| force p-p [mN] | position RMS [mm] | load |",
         "|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        f, p = r.get("force_error_N", {}), r.get("position_error_mm", {})
        mN = lambda d, k: _F(1e3 * d[k], "{:.2f}") if _Finite(d.get(k)) else "–"  # noqa: E731
        L.append(f"| {r['round']} | {r['scenario']} | {r['variant']} | "
                 f"{_F(r.get('cpu_s'), '{:.2f}')} | {r.get('status', r.get('error', ''))} | "
                 f"{mN(f, 'std')} | {mN(f, 'mean')} | "
                 f"{mN(f, 'peak_to_peak')} | {_F(p.get('rms'), '{:.4f}')} | "
                 f"{_F(r.get('load_average', [_Nan()])[0])} |")
    return L + [""]


def _Ablation(data: dict) -> list[str]:
    L = []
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

    return L


def _Accounting(data: dict) -> list[str]:
    L = []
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
    return L


def _SamplingProfile(data: dict) -> list[str]:
    L = []
    prof = data.get("profile", {})
    cats = prof.get("per_simulated_ms_us")
    if cats:
        L += [f"Per simulated ms ({prof['tool']} on the thread's CPU clock, "
              f"{prof['simulated_s']:g} s of {prof['scenario']}; each sample goes to the "
              "project file deepest in its stack, `profile.Category`):", "",
              "| part | µs CPU per simulated ms | share |", "|---|---|---|"]
        total = sum(cats.values())
        for k, v in sorted(cats.items(), key=lambda kv: -kv[1]):
            L.append(f"| {k} | {v:.0f} | {100 * v / total:.0f} % |")
        L += [f"| **total** | **{total:.0f}** | |", ""]
    if prof.get("top_self"):
        L += [
            f"Sampling profile ({prof['tool']}, {prof['simulated_s']:g} s simulated in "
            f"{prof['wall_s']:.1f} s wall, shares of the {prof.get('clock', 'wall')}; the "
            "profiler's per-call hook inflates small Python calls, so read shares, not µs): "
            "top self times",
            "",
            "| function | self [s] | share |",
            "|---|---|---|",
        ]
        for r in prof["top_self"][:15]:
            L.append(f"| `{r['function']}` | {r['self_s']:.3f} | {100 * r['share']:.1f} % |")
        L.append("")
    return L
