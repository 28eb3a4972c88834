"""The markdown report of the Section III reproduction, from the claims (`claims.py`) and run
summaries:

* `MakeReport(claims, figures, truth_description)` → markdown: the default truth at the top,
  the claims table (judged on the paper's designs, the tuned controllers' measure beside),
  the paper's designs against the tuned ones (`DesignsSection`), Fig 3c joint by joint
  (`Fig3cJointTable`), the figures, and for every claim that does not hold a paragraph
  saying why, written from the evidence (which axis dominates, contact loss, run status, RTF).
* `DescribeTruth(scenario)` → the one default truth, in words, from a `Scenario` dataclass.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping

from pa10_drake.paper.claims import AXES, DEVICE_OK_STATUSES, _Finite


def _Fmt(x, digits=3) -> str:
    v = _Finite(x)
    return "n/a" if v is None else f"{v:.{digits}g}"


def _WithUnit(x, unit: str) -> str:
    """A measured value with its unit (none for the dimensionless ratios, unit '-')."""
    return _Fmt(x, 4) if unit in ("-", "") else f"{_Fmt(x, 4)} {unit}"


def _RunSentence(ev: Mapping) -> str:
    """Status, simulated time and RTF of one run, in words."""
    if ev.get("status") == "not_run":
        return f"`{ev['run']}` was not run."
    s = f"`{ev['run']}` ended `{ev.get('status')}`"
    if ev.get("message"):
        s += f" ({ev['message']})"
    s += f" after {_Fmt(ev.get('simulated_s'))} s simulated"
    if ev.get("real_time_factor") is not None:
        s += f" at a real-time factor of {_Fmt(ev.get('real_time_factor'), 2)}"
    return s + "."


def _AxisSentence(ev: Mapping) -> str:
    """Which Cartesian axis dominates a run's position error."""
    pos = ev.get("position_error_mm") or {}
    rms, mx = pos.get("per_axis_rms") or [], pos.get("per_axis_max") or []
    if len(rms) != 3:
        return ""
    i = max(range(3), key=lambda k: rms[k])
    share = rms[i] ** 2 / max(sum(r * r for r in rms), 1e-30)
    s = (f"In `{ev['run']}` the {AXES[i]} axis dominates the error (RMS {_Fmt(rms[i])} mm, "
         f"{share * 100:.0f} % of the mean-square error; per-axis RMS x/y/z = "
         + "/".join(_Fmt(r) for r in rms) + " mm")
    if len(mx) == 3:
        s += ", per-axis max " + "/".join(_Fmt(r) for r in mx) + " mm"
    s += ")."
    whole = _Finite(pos.get("whole_run_max"))
    if whole is not None and _Finite(pos.get("max")) is not None and whole > pos["max"] * 1.05:
        s += (f" Including the start-up transient before the metrics window the max is "
              f"{_Fmt(whole)} mm.")
    return s


def _PeakSentence(ev: Mapping) -> str:
    """When the max position error happens, and how fast the reference moves then."""
    p = ev.get("position_peak") or {}
    t, v, v_max = (_Finite(p.get(k)) for k in ("t", "speed_mm_s", "reference_peak_speed_mm_s"))
    if t is None or v is None:
        return ""
    if v_max is not None and v_max < 1e-6:
        return f"Its max error occurs at t = {t:.2f} s (the tool-tip reference holds still)."
    s = f"Its max error occurs at t = {t:.2f} s, where the reference moves at {v:.3g} mm/s"
    if v_max is not None and v_max > 0:
        s += f" ({v / v_max * 100:.0f} % of its peak speed {v_max:.3g} mm/s"
        s += "; the reference is nearly at rest there, at a start, stop or reversal)" \
            if v < 0.1 * v_max else ")"
    return s + "."


def _PhaseSentence(ev: Mapping) -> str:
    """The force error split into holding / moving / the last 2 s, and its peak."""
    ph = ev.get("force_phases") or {}
    parts = []
    for name, words in (("holding", "while the reference holds still"),
                        ("moving", "while it moves"), ("last_2s", "over the last 2 s")):
        if name in ph:
            parts.append(f"RMS {_Fmt(ph[name]['rms'])} N (std {_Fmt(ph[name]['std'])} N) "
                         f"{words}")
    if not parts:
        return ""
    s = "Split in time, the force error is " + ", ".join(parts)
    peak = ph.get("peak") or {}
    if _Finite(peak.get("t")) is not None:
        s += f"; its peak, {_Fmt(peak.get('error'))} N, is at t = {peak['t']:.2f} s"
        t_c = _Finite(ev.get("contact_time_s"))
        if t_c is not None and t_c >= 0:
            s += f" ({peak['t'] - t_c:.2f} s after contact)"
    return s + "."


def _JointSentence(ev: Mapping) -> str:
    j = ev.get("joint_error_mrad") or {}
    per = j.get("per_joint_rms") or []
    if not per:
        return ""
    i = max(range(len(per)), key=lambda k: per[k])
    return (f"In `{ev['run']}` joint {i + 1} dominates (RMS {_Fmt(per[i])} mrad; per-joint "
            "RMS " + ", ".join(_Fmt(p) for p in per) + " mrad).")


def _ForceSentence(ev: Mapping) -> str:
    f = ev.get("force_error_N") or {}
    if not f:
        return ""
    s = (f"In `{ev['run']}` the contact force over the regulation window "
         f"{_WindowText(f.get('window_s'))} has mean error {_Fmt(f.get('mean'))} N, std "
         f"{_Fmt(f.get('std'))} N, peak-to-peak {_Fmt(f.get('peak_to_peak'))} N and RMS error "
         f"{_Fmt(f.get('rms'))} N")
    if _Finite(f.get("rms_from_contact")) is not None:
        s += (f" (tracking RMS from contact to the end, the ramp included: "
              f"{_Fmt(f.get('rms_from_contact'))} N)")
    loss = _Finite(f.get("contact_loss_fraction"))
    if loss is None:
        s += "; no regulation window was reached (contact never latched or the run too short)"
    elif loss > 0:
        s += f"; contact is lost for {loss * 100:.1f} % of the window"
    else:
        s += "; contact is never lost"
    t_c = _Finite(ev.get("contact_time_s"))
    if t_c is not None:
        s += f" (contact at t = {t_c:.2f} s)" if t_c >= 0 else " (no contact was detected)"
    s += "."
    t_1 = _Finite(ev.get("first_contact_s"))
    if t_c is not None and t_c >= 0 and t_1 is not None and t_1 > t_c + 0.05:
        s += (f" The approach latched contact at t = {t_c:.2f} s but the tool first touched "
              f"the wall at t = {t_1:.2f} s: a false latch — in free space the wrist sensor "
              f"already read {_Fmt(ev.get('free_space_sensor_max_N'))} N along the force "
              "direction — so the force loop drove the tool into the wall")
        if _Finite(ev.get("peak_contact_N")) is not None:
            s += f" (peak contact force {_Fmt(ev['peak_contact_N'])} N)"
        s += "."
    return s


def _WindowText(w) -> str:
    if not isinstance(w, (list, tuple)) or len(w) != 2:
        return ""
    a, b = _Finite(w[0]), _Finite(w[1])
    if a is None or b is None:
        return "(empty)"
    return f"[{a:.2f}, {b:.2f}] s"


def WhyParagraph(claim: Mapping) -> str:
    """Why a claim does not hold (or was not measured), generated from its evidence."""
    parts = []
    if claim.get("holds") is None:
        parts.append(f"Not measured. {claim.get('note') or ''}".strip())
    else:
        parts.append(f"Measured {_WithUnit(claim['measured'], claim['unit'])}; the criterion "
                     f"is {claim['criterion']}.")
        if claim.get("note"):
            parts.append(claim["note"][0].upper() + claim["note"][1:] + ".")
    force_claim = claim.get("unit") == "N"
    for ev in claim.get("evidence", []):
        parts.append(_RunSentence(ev))
        sentences = (_ForceSentence(ev), _PhaseSentence(ev)) if force_claim else \
            (_AxisSentence(ev), _PeakSentence(ev), _JointSentence(ev))
        parts += [x for x in sentences if x]
    speeds = [(ev["run"], ev["joint_speed_max_rad_s"][0]) for ev in claim.get("evidence", [])
              if len(ev.get("joint_speed_max_rad_s") or []) == 7]
    if str(claim.get("id", "")).startswith("fig6") and len(speeds) == 2:
        (ra, va), (rb, vb) = speeds
        parts.append(f"Joint 1 peaks at {va:.3g} rad/s in `{ra}` and {vb:.3g} rad/s in "
                     f"`{rb}` (×{vb / max(va, 1e-12):.2g}).")
    bad = [ev for ev in claim.get("evidence", []) if ev.get("status") not in
           (None, "not_run") + DEVICE_OK_STATUSES]
    if bad:
        parts.append("A run that does not end `ok` cannot support the claim, whatever its "
                     "numbers up to the stop.")
    return " ".join(p for p in parts if p)


def HoldsText(h) -> str:
    """`holds` in words (markdown bold for yes / no)."""
    return "not measured" if h is None else ("**yes**" if h else "**no**")


def _Cell(x) -> str:
    return str(x).replace("|", "\\|").replace("\n", " ")


def _Measured(m, e, unit: str) -> str:
    """A measured value (true tip) with the encoders' view in brackets when there is one."""
    if m is None:
        return "—"
    out = _WithUnit(m, unit)
    return out + (f" ({_WithUnit(e, unit)})" if e is not None else "")


def ClaimsTable(claims: Iterable[Mapping]) -> str:
    """The claims as a markdown table: judged on the paper's designs, the tuned controllers'
    measure of the same claim beside (— where the claim has no tuned twin)."""
    rows = ["| id | fig | claim | paper | measured (true tip) | as the encoders see it | "
            "criterion | holds | tuned: measured (encoders) | tuned: holds |",
            "|---|---|---|---|---|---|---|---|---|---|"]
    for c in claims:
        m = "—" if c["measured"] is None else _WithUnit(c["measured"], c["unit"])
        e = c.get("measured_encoder")
        e = "—" if e is None else _WithUnit(e, c["unit"])
        tuned = c.get("tuned")
        tm = "—" if not tuned else _Measured(tuned["measured"], tuned.get("measured_encoder"),
                                             c["unit"])
        th = "—" if not tuned else HoldsText(tuned["holds"])
        rows.append("| " + " | ".join(_Cell(x) for x in (
            f"`{c['id']}`", c["figure"], c["claim"], c["paper"], m, e, c.get("criterion", ""),
            HoldsText(c["holds"]), tm, th)) + " |")
    return "\n".join(rows)


# The conventional OSC on the 1 N wall, three ways (the table): run key, in words.
DESIGN_ROWS = (
    ("fig7_force/conventional_1N", "tuned (a share of τ̂_f at the trajectory's velocity, "
                                   "link-side estimate), its tuned period"),
    ("fig7_force/conventional_paper_1N", "paper's eq 16 (τ̂_f at the measured velocity, the "
                                         "whole estimate), the tuned conventional's period"),
    ("fig7_force/conventional_paper_8kHz_1N", "paper's eq 16, 8 kHz (controller, plant, "
                                              "encoders, F/T at 1.25e-4 s)"),
    ("fig7_force/conventional_10N", "tuned, 10 N"),
    ("fig7_force/conventional_paper_10N", "paper's eq 16, 10 N (Fig 7c)"),
    ("fig7_force/conventional_paper_8kHz_10N", "paper's eq 16, 8 kHz, 10 N (ref [15])"),
    ("fig7_force/multirate_1N", "multi-rate, tuned, 1 N"),
    ("fig7_force/multirate_paper_1N", "multi-rate, paper's (inner law, K_mp 4000), 1 N"),
    ("fig7_force/multirate_10N", "multi-rate, tuned, 10 N"),
    ("fig7_force/multirate_paper_10N", "multi-rate, paper's, 10 N"),
)


DESIGNS_TEXT = (
    "Every claim above is judged on the paper's own controllers as written "
    "(`diagrams/fragments/paper_designs.yaml`, which says which option expresses which "
    "equation), the tuned ones (`diagrams/fragments/tuned_gains.yaml`) beside them. The "
    "difference that decides the force claims is where the friction estimate is evaluated. "
    "The paper's eq 16 adds the whole viscous + Coulomb estimate at the *measured* joint "
    "velocity; the multi-rate OSC's eq 18 at its reference velocity, which eq 21 re-bases on "
    "the measured one every outer period. Pressed against a wall, a joint hardly moves, so "
    "that velocity is encoder noise wandering through zero, and F̂c·tanh(v/w) (w = 0.01 rad/s) "
    "switches by 2F̂c at every crossing: a relay of several N·m on the shoulder and elbow, "
    "fed by a cold-identified estimate above the warm arm's friction on most joints "
    "(docs/truth.md), which drives the contact into the limit cycle the paper shows in "
    "Fig 7c. The tuned controllers evaluate the estimate at the trajectory's own joint "
    "velocity J̄ Ω ẋ_d, zero while the arm presses, and apply a share of it "
    "(`friction_compensation_scale`), so no noise toggles it. The force metrics are over the "
    "regulation window (contact + ramp + settling to the end); `rms_from_contact` is the "
    "tracking RMS from contact to the end, the set-point ramp included.")


def DesignsSection(runs: Iterable[Mapping]) -> str:
    """The paper's designs against the tuned ones, in words (`DESIGNS_TEXT`), and the force
    runs' std, peak-to-peak, contact loss and RMS from contact (`DESIGN_ROWS`)."""
    by = {r.get("run"): r for r in runs}
    rows = ["| run | design | status | force std [N] | peak-to-peak [N] | contact lost | "
            "RMS from contact [N] |", "|---|---|---|---|---|---|---|"]
    for key, words in DESIGN_ROWS:
        s = by.get(key)
        if s is None:
            continue
        f = s.get("force_error_N") or {}
        loss = _Finite(f.get("contact_loss_fraction"))
        rows.append("| " + " | ".join(_Cell(x) for x in (
            f"`{key}`", words, s.get("status", ""), _Fmt(f.get("std")),
            _Fmt(f.get("peak_to_peak")), "n/a" if loss is None else f"{loss * 100:.0f} %",
            _Fmt(f.get("rms_from_contact")))) + " |")
    return DESIGNS_TEXT + ("\n\n" + "\n".join(rows) if len(rows) > 2 else "")


def Fig3cJointTable(runs: Iterable[Mapping]) -> str:
    """Fig 3c joint by joint: IJC and CT RMS error [mrad] on the true link angles and as the
    motor encoders see them (the paper's measure), their ratios, and the encoders' max ratio."""
    by = {r.get("run"): r for r in runs}

    def Block(key, block):
        return (by.get(key) or {}).get(block) or {}

    blocks = {b: (Block("fig3c_joint_tracking/ijc", b), Block(
        "fig3c_joint_tracking/computed_torque", b))
        for b in ("joint_error_mrad", "joint_error_encoder_mrad")}
    keys = ("per_joint_rms", "per_joint_max")
    if not all(len(d.get(k) or []) == 7 for pair in blocks.values() for d in pair for k in keys):
        return ""
    (li, lc), (ei, ec) = blocks["joint_error_mrad"], blocks["joint_error_encoder_mrad"]

    def Ratio(a, b):
        return _Fmt(a / b if b else None)

    rows = ["| joint | link: IJC RMS | CT RMS | IJC / CT | encoders: IJC RMS | CT RMS | "
            "IJC / CT | encoders: IJC / CT of the max |", "|---|---|---|---|---|---|---|---|"]
    for j in range(7):
        a, b = li["per_joint_rms"][j], lc["per_joint_rms"][j]
        c, d = ei["per_joint_rms"][j], ec["per_joint_rms"][j]
        e, f = ei["per_joint_max"][j], ec["per_joint_max"][j]
        rows.append(f"| {j + 1} | {_Fmt(a)} | {_Fmt(b)} | {Ratio(a, b)} | {_Fmt(c)} | "
                    f"{_Fmt(d)} | {Ratio(c, d)} | {Ratio(e, f)} |")
    rows.append(f"| all | {_Fmt(li.get('rms'))} | {_Fmt(lc.get('rms'))} | "
                f"{Ratio(li.get('rms'), lc.get('rms'))} | {_Fmt(ei.get('rms'))} | "
                f"{_Fmt(ec.get('rms'))} | {Ratio(ei.get('rms'), ec.get('rms'))} | "
                f"{Ratio(ei.get('max'), ec.get('max'))} |")
    return ("Joint errors [mrad] on the true link angles (`joint_error_mrad`) and as the "
            "motor encoders see them (`joint_error_encoder_mrad`: the paper's measure, blind to "
            "the drives' deflection), `fig3c_joint_tracking`:\n\n" + "\n".join(rows))


def SideBySideTable(studies: Mapping[str, list[Mapping]]) -> str:
    """One row per claim id, for each study (name → claims) its measured value (true tip; the
    encoders' view in brackets) and whether it holds."""
    names = list(studies)
    by_id = {n: {c["id"]: c for c in studies[n]} for n in names}
    ids = list(dict.fromkeys(c["id"] for n in names for c in studies[n]))
    rows = ["| id | fig | paper | " + " | ".join(f"{n}: measured | holds" for n in names) + " |",
            "|---|---|---|" + "---|---|" * len(names)]
    for i in ids:
        first = next(by_id[n][i] for n in names if i in by_id[n])
        cells = [f"`{i}`", first["figure"], first["paper"]]
        for n in names:
            c = by_id[n].get(i)
            if c is None:
                cells += ["—", "—"]
                continue
            m = "—" if c["measured"] is None else _WithUnit(c["measured"], c["unit"])
            if c.get("measured_encoder") is not None:
                m += f" ({_WithUnit(c['measured_encoder'], c['unit'])})"
            cells += [m, HoldsText(c["holds"])]
        rows.append("| " + " | ".join(_Cell(x) for x in cells) + " |")
    return "\n".join(rows)


def TorqueCell(s: Mapping) -> str:
    """The `torque` block in one cell: joints 1–4 (the large drives) rate RMS range, the
    largest sign-flip share among them, and the worst joint's saturated share."""
    t = s.get("torque")
    if not isinstance(t, Mapping) or not t.get("rate_rms"):
        return "—"
    rate = [_Finite(x) for x in t["rate_rms"][:4]]
    flips = [_Finite(x) for x in t.get("sign_flip_fraction", [])[:4]]
    sat = [_Finite(x) for x in t.get("saturated_fraction", [])]
    if any(x is None for x in rate):
        return "n/a"
    j = max(range(len(flips)), key=lambda k: flips[k] or 0.0) if flips else 0
    out = f"rate {min(rate) / 1e3:.2g}–{max(rate) / 1e3:.2g} kN·m/s"
    if flips and flips[j] is not None:
        out += f", flips {flips[j] * 100:.0f} % (j{j + 1})"
    if sat and all(x is not None for x in sat):
        out += f", sat {max(sat) * 100:.2g} %"
    return out


def RunsTable(runs: Iterable[Mapping]) -> str:
    """One row per run: status, simulated / wall time, RTF, headline metric, and the torque
    block (`TorqueCell`: joints 1–4 torque-rate RMS, sign flips between log samples, time
    saturated) — a gear train pays for a chattering torque, so it is part of the verdict."""
    rows = ["| run | controller | status | simulated [s] | wall [s] | RTF | headline | torque |",
            "|---|---|---|---|---|---|---|---|"]
    for r in runs:
        rows.append("| " + " | ".join(_Cell(x) for x in (
            f"`{r.get('run')}`", r.get("controller", ""), r.get("status", ""),
            _Fmt(r.get("simulated_s")), _Fmt(r.get("wall_s")),
            _Fmt(r.get("real_time_factor"), 2), Headline(r), TorqueCell(r))) + " |")
    return "\n".join(rows)


def Headline(s: Mapping) -> str:
    """The one metric that matters for a run's figure (with the encoders' view of the tip
    error beside the true tip's when the run has it)."""
    f = s.get("force_error_N")
    if isinstance(f, Mapping) and _Finite(f.get("rms")) is not None:
        out = (f"force RMS err {_Fmt(f.get('rms'))} N, std {_Fmt(f.get('std'))} N, p-p "
               f"{_Fmt(f.get('peak_to_peak'))} N, loss {_Fmt(f.get('contact_loss_fraction'))}")
        if _Finite(f.get("rms_from_contact")) is not None:
            out += f", RMS from contact {_Fmt(f.get('rms_from_contact'))} N"
        return out
    p = s.get("position_error_mm")
    if isinstance(p, Mapping) and _Finite(p.get("rms")) is not None:
        out = f"pos RMS {_Fmt(p.get('rms'))} mm, max {_Fmt(p.get('max'))} mm"
        e = s.get("position_error_encoder_mm")
        if isinstance(e, Mapping) and _Finite(e.get("rms")) is not None:
            out += f" (encoders: {_Fmt(e.get('rms'))} / {_Fmt(e.get('max'))} mm)"
        return out
    j = s.get("joint_error_mrad")
    if isinstance(j, Mapping) and _Finite(j.get("rms")) is not None:
        return f"joint RMS {_Fmt(j.get('rms'))} mrad, max {_Fmt(j.get('max'))} mrad"
    return s.get("message", "") or "—"


def MakeReport(
    claims: list[Mapping],
    figures: Mapping[str, str] | Iterable[tuple[str, str]],
    truth_description: str,
    *,
    title: str = "Reproduction of Vuong & Ang, Section III (multi-rate OSC, PA10)",
    notes: Iterable[str] = (),
    runs: Iterable[Mapping] = (),
) -> str:
    """The markdown report.

    Args:
        claims: `MakeClaims`'s output.
        figures: caption → image path (relative to the report), in display order.
        truth_description: the one default truth of every experiment (`DescribeTruth`).
        title: the H1 title.
        notes: paragraphs placed after the truth (gains used, command, run time, …).
        runs: run summaries (with a `run` key) for the table of runs.
    """
    claims = list(claims)
    figures = list(figures.items()) if isinstance(figures, Mapping) else list(figures)
    n_hold = sum(1 for c in claims if c["holds"] is True)
    n_fail = sum(1 for c in claims if c["holds"] is False)
    n_none = sum(1 for c in claims if c["holds"] is None)
    out = [f"# {title}", "",
           "## Default truth (one for all experiments)", "", truth_description.strip(), ""]
    for n in notes:
        out += [n.strip(), ""]
    tuned = [c["tuned"] for c in claims if c.get("tuned")]
    t_hold = sum(1 for c in tuned if c["holds"] is True)
    out += ["## Claims", "",
            f"{n_hold} of {len(claims)} claims hold, {n_fail} do not, {n_none} not measured, "
            "judged on the paper's designs"
            + (f"; on the tuned controllers {t_hold} of the {len(tuned)} claims they can be "
               "measured on hold." if tuned else "."),
            "", ClaimsTable(claims), ""]
    runs = list(runs)
    if any(c.get("tuned") for c in claims) or runs:
        section = DesignsSection(runs)
        out += ["## The paper's designs and the tuned ones", "", section, ""]
    joints = Fig3cJointTable(runs)
    if joints:
        out += ["## Fig 3c joint by joint", "", joints, ""]
    if figures:
        out += ["## Figures", ""]
        for caption, path in figures:
            out += [f"**{caption}**", "", f"![{caption}]({path})", ""]
    failing = [c for c in claims if c["holds"] is not True]
    if failing:
        out += ["## Claims that do not hold, and why", ""]
        for c in failing:
            status = "not measured" if c["holds"] is None else "does not hold"
            out += [f"### `{c['id']}` ({status})", "", WhyParagraph(c), ""]
    if runs:
        out += ["## Runs", "", RunsTable(runs), ""]
    return "\n".join(out).rstrip() + "\n"


def _Range(values) -> str:
    v = [float(x) for x in values]
    return f"{v[0]:g}" if min(v) == max(v) else f"{min(v):g}…{max(v):g}"


def DescribeTruth(scenario) -> str:
    """The truth robot, sensors and identified model of `scenario` (a `Scenario`), in words."""
    r = scenario.robot
    m = scenario.identified_model
    fe = scenario.friction_estimate
    lines = [f"- Plant: discrete MultibodyPlant, time step {r.plant.time_step * 1e3:g} ms, "
             f"`{r.plant.discrete_contact_approximation}` contact."]
    d = r.drive
    if d.elastic:
        lines.append(
            f"- Drives (truth): flexible harmonic drives, three-segment stiffness K1 "
            f"{_Range(d.stiffness_k1)} … K3 {_Range(d.stiffness_k3)} N·m/rad (breakpoints "
            f"{_Range(d.stiffness_t1)} / {_Range(d.stiffness_t2)} N·m), damping "
            f"{_Range(d.transmission_damping)} N·m·s/rad, motor-side encoders and friction.")
    else:
        lines.append("- Drives (truth): rigid joints (the rotors' inertia on the joints).")
    lines.append(
        f"- Torque path: torque-constant gain {_Range(d.torque_constant_gain)} (true / nominal), "
        f"saturation {'on' if d.saturate else 'off'}, amplifier "
        + (f"first-order lag at {d.amplifier_bandwidth_hz:g} Hz."
           if d.amplifier_bandwidth_hz > 0 else "without lag."))
    f = r.friction
    if f.enabled:
        w = f.warmup
        extras = []
        if any(c > 0 for c in f.load_coefficient):
            extras.append(f"load dependence c_L {_Range(f.load_coefficient)}")
        if w.enabled:
            extras.append(f"warm-up to {w.warm_coulomb_fraction:g}× (Coulomb) / "
                          f"{w.warm_viscous_fraction:g}× (viscous) with τ {w.time_constant:g} s, "
                          f"{w.time_since_power_on:g} s after power-on")
        where = "at the motors" if d.elastic else "at the joints"
        lines.append(
            f"- Joint friction (truth, {where}): LuGre with Stribeck, asymmetry, position "
            f"ripple{''.join(', ' + e for e in extras)}; cold Coulomb {_Range(f.coulomb)} N·m, "
            f"breakaway {_Range(f.static)} N·m, Stribeck velocity {_Range(f.stribeck_velocity)} "
            f"rad/s, viscous {_Range(f.viscous)} N·m·s/rad, asymmetry {_Range(f.asymmetry)}, "
            f"{len(f.ripple)} ripple harmonic(s).")
    else:
        lines.append("- Joint friction (truth): none.")
    lines.append(
        "- Controllers' friction estimate (eqs 16, 18): "
        + (f"viscous + Coulomb, F̂c {_Range(fe.coulomb)} N·m, σ̂2 {_Range(fe.viscous)} "
           f"N·m·s/rad, tanh width {fe.sign_width:g} rad/s." if fe.enabled else "none."))
    if m.exact:
        lines.append("- Identified model: exact (the truth's inertial parameters).")
    else:
        com = [abs(c) for row in m.com_offset for c in row]
        lines.append(
            f"- Identified model: link masses scaled {_Range(m.mass_scale)}, COM offsets up to "
            f"{max(com) * 1e3:g} mm, rotor inertia scale {m.rotor_inertia_scale:g}"
            + (f", random mass std {m.random_mass_std:g}" if m.random_mass_std else "")
            + (f", random COM std {m.random_com_std * 1e3:g} mm" if m.random_com_std else "")
            + ".")
    e = r.encoders
    lines.append("- Encoders: ideal." if e.ideal else
                 f"- Encoders: {e.resolution:.3g} rad resolution, sampled every "
                 f"{e.period * 1e3:g} ms, velocity by differences low-passed at "
                 f"{e.velocity_cutoff_hz:g} Hz.")
    s = r.ft_sensor
    lines.append("- Wrist F/T sensor: ideal." if s.ideal else
                 f"- Wrist F/T sensor: sampled every {s.period * 1e3:g} ms, force bias up to "
                 f"{max(abs(b) for b in s.bias[:3]):g} N, noise std {_Range(s.noise_std[:3])} N, "
                 f"resolution {_Range(s.resolution[:3])} N, {s.cutoff_hz:g} Hz low-pass, "
                 f"bias random walk {_Range(s.bias_drift[:3])} N/√s"
                 + (", tared at start." if s.tare_at_start else "."))
    w = r.wall
    lines.append(f"- Wall (force experiments): point-contact stiffness {w.stiffness:g} N/m "
                 f"(in series with the 1e6 N/m tip), Hunt–Crossley dissipation "
                 f"{w.dissipation:g} s/m, friction {w.friction:g}.")
    return "\n".join(lines)


# Fields of a scenario that belong to the experiment, not to the truth.
EXPERIMENT_FIELDS = (
    ("robot", "initial_q"), ("robot", "initial_v"),
    ("robot", "wall", "enabled"), ("robot", "wall", "position"), ("robot", "wall", "rpy"),
    ("robot", "wall", "size"),
)


TRUTH_SECTIONS = ("robot", "identified_model", "friction_estimate", "drive_estimate")


def TruthDifferences(reference: Mapping, other: Mapping) -> list[str]:
    """Dotted fields where `other`'s truth (robot, identified model, friction estimate)
    differs from `reference`'s (both `scenario.ScenarioData` of a Scenario); the experiment's
    own fields (start pose, wall placement) are ignored."""
    out = []

    def Walk(a, b, path):
        if path in EXPERIMENT_FIELDS:
            return
        if isinstance(a, Mapping) and isinstance(b, Mapping):
            for k in sorted(set(a) | set(b)):
                Walk(a.get(k), b.get(k), path + (k,))
        elif a != b:
            out.append(".".join(path) + f" = {b!r}" if not isinstance(b, (list, dict))
                       or len(str(b)) < 60 else ".".join(path))

    for section in TRUTH_SECTIONS:
        Walk(reference.get(section), other.get(section), (section,))
    return out
