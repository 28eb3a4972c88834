"""The paper's claims, decided from run summaries: `MakeClaims(results)` → a list of claims
`{id, figure, claim, paper, measured, unit, holds}` plus `criterion` (the test that decides
`holds`), `evidence` (the numbers behind it) and `note`. `holds` is None when the value could
not be measured (the reason is in `note`).

Every claim is judged on the paper's own designs as written (`paper_experiments.PAPER_RUNS`:
the conventional OSC with eq 16 at the measured velocity, the multi-rate OSC with its inner
law and K_mp 4000; diagrams/fragments/paper_designs.yaml); where the same claim can be
measured on the tuned controllers (diagrams/fragments/tuned_gains.yaml), `tuned` holds that
measure beside it (`measured`, `measured_encoder`, `holds`, `criterion`, `runs`), else None.

`results` maps run keys `"<file stem>/<scenario name>"` (e.g. `"fig4_line/multirate"`) to
summaries; a missing key, or a summary with `status: not_run`, makes its claims unmeasured.
Pure functions on plain dicts, testable without simulating.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Mapping

from pa10_drake.paper.paper_experiments import PAPER_8KHZ_RUNS, PAPER_RUNS

OK_STATUSES = ("ok",)


# The device benchmark reports contact loss as its status; the numbers are still measured.
DEVICE_OK_STATUSES = ("ok", "contact_lost")


AXES = "xyz"


CLAIM_IDS = (
    "fig3c_ct_over_ijc_rms_ratio",
    "fig3c_ct_over_ijc_min_joint_ratio",
    "fig4_conventional_over_multirate_rms_ratio",
    "fig4_multirate_max_mm",
    "fig5_low_speed_max_mm",
    "fig5_high_speed_max_mm",
    "fig6_null_ratio",
    "fig6_max_mm",
    "fig7_1N_multirate_std_N",
    "fig7_1N_conventional_peak_to_peak_N",
    "fig7_1N_conventional_8kHz_peak_to_peak_N",
    "fig7_10N_multirate_std_N",
    "fig7_10N_conventional_peak_to_peak_N",
    "fig7_10N_conventional_8kHz_std_N",
    "fig9_multirate_rms_N",
    "fig9_device_rms_N",
    "sanity_ideal_multirate_max_mm",
    "sanity_ideal_conventional_max_mm",
)


# Bounds that decide `holds` (the paper's statement, or the reading of it).
FIG3C_MIN_RATIO = 5.0  # [-]


# [-] the paper's Fig 3c plots each joint's error: CT "significantly" better on every joint,
# read as every joint's RMS error at least halved (IJC / CT ≥ 2 on the worst joint)
FIG3C_MIN_JOINT_RATIO = 2.0


FIG4_MIN_RATIO = 3.0  # [-]


FIG4_MAX_MM = 1.0  # [mm] (the paper's figure: ~0.1 mm)


FIG4_AIM_MM = 0.1  # [mm]


FIG5_MAX_MM = 0.1  # [mm]


FIG6_MAX_RATIO = 1.5  # [-]


FIG6_MAX_MM = 1.0  # [mm]


FIG7_1N_MAX_STD = 0.1  # [N]


FIG7_1N_MIN_CONVENTIONAL_P2P = 1.0  # [N]


FIG7_10N_MIN_P2P_FACTOR = 2.0  # [-] conventional p-p ≥ this × multi-rate p-p: "chatter"


# [-] ref [15] at 8 kHz: "a similar performance as in Figure 7d" (the multi-rate at 10 N),
# read as a force std within this factor of the multi-rate's
FIG7_8KHZ_SIMILAR_FACTOR = 2.0


FIG9_SIMILAR_FACTOR = 2.0  # [-] "similar": the larger RMS ≤ this × the smaller


SANITY_MAX_MM = 0.05  # [mm]


def _Finite(x) -> float | None:
    try:
        v = float(x)
    except (TypeError, ValueError):
        return None
    return v if math.isfinite(v) else None


def _Summary(results: Mapping, key: str) -> dict | None:
    s = results.get(key)
    if not isinstance(s, Mapping) or s.get("status") == "not_run":
        return None
    return dict(s)


def _Value(summary: Mapping | None, *path) -> float | None:
    x = summary
    for p in path:
        if not isinstance(x, Mapping) or p not in x:
            return None
        x = x[p]
    return _Finite(x)


def _Missing(results: Mapping, keys: Iterable[str]) -> list[str]:
    """A reason for every run of `keys` that is absent or was not run."""
    out = []
    for k in keys:
        s = results.get(k)
        if not isinstance(s, Mapping):
            out.append(f"run {k} is absent")
        elif s.get("status") == "not_run":
            out.append(f"run {k} was not run: {s.get('message', 'no reason given')}")
    return out


def _RunEvidence(key: str, s: Mapping | None) -> dict:
    """What every claim carries about one of its runs."""
    if s is None:
        return {"run": key, "status": "not_run"}
    ev = {"run": key, "status": s.get("status"), "message": s.get("message", ""),
          "simulated_s": _Finite(s.get("simulated_s")),
          "real_time_factor": _Finite(s.get("real_time_factor"))}
    pos = s.get("position_error_mm")
    if isinstance(pos, Mapping):
        ev["position_error_mm"] = {k: pos.get(k) for k in
                                   ("rms", "max", "final", "per_axis_rms", "per_axis_max",
                                    "whole_run_max") if k in pos}
    enc = s.get("position_error_encoder_mm")
    if isinstance(enc, Mapping):
        ev["position_error_encoder_mm"] = {k: enc.get(k) for k in ("rms", "max", "final")
                                           if k in enc}
    for key in ("joint_error_mrad", "joint_error_encoder_mrad"):
        if isinstance(s.get(key), Mapping):
            j = s[key]
            ev[key] = {k: j.get(k) for k in ("rms", "max", "per_joint_rms", "per_joint_max")
                       if k in j}
    if isinstance(s.get("force_error_N"), Mapping):
        ev["force_error_N"] = dict(s["force_error_N"])
    for k in ("contact_time_s", "metrics_window_start_s", "position_peak",
              "joint_speed_max_rad_s", "force_phases", "first_contact_s", "peak_contact_N",
              "free_space_sensor_max_N"):
        if k in s:
            ev[k] = s[k]
    return ev


def _Claim(cid, figure, claim, paper, measured, unit, holds, criterion, evidence, note="",
           measured_encoder=None):
    """One claim. `measured_encoder`: for a tool-tip position claim, the same metric as the
    paper could measure it — the forward kinematics of the (motor) encoder readings,
    `position_error_encoder_mm` — beside `measured`, the true tool tip's."""
    return {"id": cid, "figure": figure, "claim": claim, "paper": paper,
            "measured": measured, "measured_encoder": measured_encoder, "unit": unit,
            "holds": holds, "criterion": criterion, "evidence": evidence, "note": note}


ENCODER_TWINS = {"position_error_mm": "position_error_encoder_mm",
                 "joint_error_mrad": "joint_error_encoder_mrad"}


def _EncoderPath(path):
    """The encoders' twin of a `position_error_mm` or `joint_error_mrad` path (else None)."""
    return (ENCODER_TWINS[path[0]],) + tuple(path[1:]) \
        if path and path[0] in ENCODER_TWINS else None


def _Valid(s: Mapping | None, statuses=OK_STATUSES) -> bool:
    return s is not None and s.get("status") in statuses


def _RatioClaim(results, cid, figure, claim, paper, key_num, key_den, path, bound, unit_note):
    s_num, s_den = _Summary(results, key_num), _Summary(results, key_den)
    num, den = _Value(s_num, *path), _Value(s_den, *path)
    ev = [_RunEvidence(key_num, s_num), _RunEvidence(key_den, s_den)]
    missing = _Missing(results, (key_num, key_den))
    crit = f"{key_num} {'.'.join(path)} / {key_den} {'.'.join(path)} ≥ {bound:g}"
    if missing or num is None or den is None or den <= 0.0:
        why = "; ".join(missing) or f"no finite {'.'.join(path)} in both runs"
        return _Claim(cid, figure, claim, paper, None, "-", None, crit, ev,
                      f"not measured: {why}")
    ratio = num / den
    holds = bool(ratio >= bound and _Valid(s_num) and _Valid(s_den))
    note = f"{num:.4g} / {den:.4g} {unit_note}"
    if ratio < 1.0:
        note += (f"; the relation is reversed: `{key_den}` has the larger error, "
                 f"{1.0 / ratio:.3g} times `{key_num}`'s")
    encoder = None
    if _EncoderPath(path):
        en, ed = _Value(s_num, *_EncoderPath(path)), _Value(s_den, *_EncoderPath(path))
        encoder = en / ed if en is not None and ed else None
    return _Claim(cid, figure, claim, paper, ratio, "-", holds, crit, ev, note,
                  measured_encoder=encoder)


def _BoundClaim(results, cid, figure, claim, paper, key, path, bound, unit, *, above=False,
                strict=False, extra=None, statuses=OK_STATUSES):
    """measured = summary[path]; holds when ≤ bound (or > / ≥ bound with `above`)."""
    s = _Summary(results, key)
    v = _Value(s, *path)
    ev = [_RunEvidence(key, s)]
    op = (">" if strict else "≥") if above else ("<" if strict else "≤")
    crit = f"{key} {'.'.join(path)} {op} {bound:g} {unit}"
    missing = _Missing(results, (key,))
    if missing or v is None:
        why = "; ".join(missing) or f"{'.'.join(path)} not available (run status " \
                                    f"{s.get('status') if s else 'absent'})"
        return _Claim(cid, figure, claim, paper, None, unit, None, crit, ev,
                      f"not measured: {why}")
    ok = (v > bound if strict else v >= bound) if above else (v < bound if strict else v <= bound)
    holds = bool(ok and _Valid(s, statuses))
    note = ""
    if extra is not None:
        extra_ok, extra_crit, extra_note = extra(s)
        crit += f" and {extra_crit}"
        holds = holds and extra_ok
        note = extra_note
    encoder = _Value(s, *_EncoderPath(path)) if _EncoderPath(path) else None
    return _Claim(cid, figure, claim, paper, v, unit, holds, crit, ev, note,
                  measured_encoder=encoder)


def _NoContactLoss(s):
    f = _Value(s, "force_error_N", "contact_loss_fraction")
    ok = f is not None and f == 0.0
    note = "" if f is None else ("no contact loss" if f == 0.0 else
                                 f"contact lost for {f * 100:.2f} % of the regulation window")
    return ok, "contact_loss_fraction = 0", note


def JointRatios(s_ijc: Mapping | None, s_ct: Mapping | None, stat: str = "rms",
                block: str = "joint_error_encoder_mrad") -> list[float] | None:
    """IJC / CT of each joint's error (`per_joint_rms` or `per_joint_max` of `block`: the
    encoders' view, the paper's measure, by default), None when either run lacks it."""
    a = ((s_ijc or {}).get(block) or {}).get(f"per_joint_{stat}") or []
    b = ((s_ct or {}).get(block) or {}).get(f"per_joint_{stat}") or []
    if len(a) != len(b) or not a or any(_Finite(x) is None for x in a + b) or min(b) <= 0:
        return None
    return [float(x) / float(y) for x, y in zip(a, b)]


def _Fig3cClaims(results: Mapping, K: Callable[[str], str]) -> list[dict]:
    """Fig 3c: computed torque against IJC, over all joints and joint by joint."""
    claims = []
    k_ijc, k_ct = K("fig3c_joint_tracking/ijc"), K("fig3c_joint_tracking/computed_torque")
    claims.append(_RatioClaim(
        results, "fig3c_ct_over_ijc_rms_ratio", "3c",
        "computed torque with the identified model tracks the joint trajectory much better "
        "than independent joint control (IJC RMS / CT RMS joint error)",
        "CT clearly better than IJC", k_ijc, k_ct, ("joint_error_mrad", "rms"),
        FIG3C_MIN_RATIO, "mrad RMS"))
    s_ijc, s_ct = _Summary(results, k_ijc), _Summary(results, k_ct)
    ratios = JointRatios(s_ijc, s_ct)
    ev = [_RunEvidence(k_ijc, s_ijc), _RunEvidence(k_ct, s_ct)]
    crit = (f"min over joints of {k_ijc} / {k_ct} per-joint RMS error as the encoders see it "
            f"≥ {FIG3C_MIN_JOINT_RATIO:g} (the paper's measure: its Fig 3c plots each joint's "
            "error from the PA10's motor encoders)")
    claim = ("computed torque tracks every joint better than IJC, as Fig 3c's per-joint "
             "curves show (the worst joint's IJC RMS / CT RMS error, encoders)")
    missing = _Missing(results, (k_ijc, k_ct))
    if missing or ratios is None:
        claims.append(_Claim(
            "fig3c_ct_over_ijc_min_joint_ratio", "3c", claim, "CT clearly better than IJC",
            None, "-", None, crit, ev,
            "not measured: " + ("; ".join(missing) or "no per-joint encoder RMS in both "
                                "runs")))
        return claims
    worst = min(range(len(ratios)), key=lambda j: ratios[j])
    maxima = JointRatios(s_ijc, s_ct, "max")
    link = JointRatios(s_ijc, s_ct, block="joint_error_mrad")
    note = ("per-joint IJC / CT RMS as the encoders see it " +
            ", ".join(f"{r:.3g}" for r in ratios)
            + f" (joints 1–{len(ratios)}); the worst is joint {worst + 1}")
    if maxima is not None:
        note += "; of the max errors " + ", ".join(f"{r:.3g}" for r in maxima)
    if link is not None:
        note += ("; on the true link angles (the drives' deflection included) "
                 + ", ".join(f"{r:.3g}" for r in link) + f", worst {min(link):.3g}")
    claims.append(_Claim(
        "fig3c_ct_over_ijc_min_joint_ratio", "3c", claim, "CT clearly better than IJC",
        ratios[worst], "-",
        bool(ratios[worst] >= FIG3C_MIN_JOINT_RATIO and _Valid(s_ijc) and _Valid(s_ct)),
        crit, ev, note))
    return claims


def _Fig4Claims(results: Mapping, K: Callable[[str], str]) -> list[dict]:
    """Fig 4: the conventional against the multi-rate OSC on the line."""
    claims = []
    claims.append(_RatioClaim(
        results, "fig4_conventional_over_multirate_rms_ratio", "4",
        "the multi-rate OSC tracks the 0.2 m line much better than the conventional OSC "
        "(conventional RMS / multi-rate RMS position error)",
        "(I) conventional clearly worse than (II) multi-rate", K("fig4_line/conventional"),
        K("fig4_line/multirate"), ("position_error_mm", "rms"), FIG4_MIN_RATIO, "mm RMS"))
    c = _BoundClaim(
        results, "fig4_multirate_max_mm", "4",
        "multi-rate OSC max position error on the line",
        "≈ 0.1 mm (Fig 4 II)", K("fig4_line/multirate"), ("position_error_mm", "max"),
        FIG4_MAX_MM, "mm")
    if c["measured"] is not None:
        c["note"] = (f"aim {FIG4_AIM_MM:g} mm (the paper's figure): "
                     f"{'met' if c['measured'] <= FIG4_AIM_MM else 'not met'}")
    claims.append(c)
    return claims


def _Fig5Claims(results: Mapping, K: Callable[[str], str]) -> list[dict]:
    """Fig 5: the star at low and high speed, the same gains."""
    claims = []
    for speed in ("low", "high"):
        claims.append(_BoundClaim(
            results, f"fig5_{speed}_speed_max_mm", "5",
            f"multi-rate OSC max position error on the star at {speed} speed "
            f"({'2' if speed == 'low' else '1'} s per segment)",
            "≈ 0.1 mm even at ~0.1 m/s", K(f"fig5_star/multirate_{speed}_speed"),
            ("position_error_mm", "max"), FIG5_MAX_MM, "mm"))
    return claims


def _Fig6Claims(results: Mapping, K: Callable[[str], str]) -> list[dict]:
    """Fig 6: two null-space trajectories."""
    claims = []
    ka, kb = K("fig6_null_space/multirate_null_a"), K("fig6_null_space/multirate_null_b")
    sa, sb = _Summary(results, ka), _Summary(results, kb)
    ra, rb = _Value(sa, "position_error_mm", "rms"), _Value(sb, "position_error_mm", "rms")
    ev = [_RunEvidence(ka, sa), _RunEvidence(kb, sb)]
    crit = f"max(rms_a, rms_b) / min(rms_a, rms_b) ≤ {FIG6_MAX_RATIO:g}"
    missing = _Missing(results, (ka, kb))
    if missing or ra is None or rb is None or min(ra, rb) <= 0.0:
        claims.append(_Claim(
            "fig6_null_ratio", "6", "task errors under two different null-space motions are of "
            "the same size (range and null space decoupled)", "about the same order of "
            "magnitude", None, "-", None, crit, ev,
            "not measured: " + ("; ".join(missing) or "no finite RMS in both runs")))
    else:
        ratio = max(ra, rb) / min(ra, rb)
        claims.append(_Claim(
            "fig6_null_ratio", "6", "task errors under two different null-space motions are of "
            "the same size (range and null space decoupled)", "about the same order of "
            "magnitude", ratio, "-", bool(ratio <= FIG6_MAX_RATIO and _Valid(sa) and _Valid(sb)),
            crit, ev, f"rms_a {ra:.4g} mm, rms_b {rb:.4g} mm"))
    ma, mb = _Value(sa, "position_error_mm", "max"), _Value(sb, "position_error_mm", "max")
    crit = f"max({ka}, {kb}) position_error_mm.max ≤ {FIG6_MAX_MM:g} mm"
    if missing or ma is None or mb is None:
        claims.append(_Claim(
            "fig6_max_mm", "6", "multi-rate OSC max position error while the null space moves",
            "same order as Figs 4–5 (~0.1 mm)", None, "mm", None, crit, ev,
            "not measured: " + ("; ".join(missing) or "no finite max in both runs")))
    else:
        m = max(ma, mb)
        claims.append(_Claim(
            "fig6_max_mm", "6", "multi-rate OSC max position error while the null space moves",
            "same order as Figs 4–5 (~0.1 mm)", m, "mm",
            bool(m <= FIG6_MAX_MM and _Valid(sa) and _Valid(sb)), crit, ev,
            f"null a {ma:.4g} mm, null b {mb:.4g} mm"))
    return claims


def _Fig7Claims(results: Mapping, K: Callable[[str], str]) -> list[dict]:
    """Fig 7: force regulation at 1 N and 10 N."""
    claims = []
    claims.append(_BoundClaim(
        results, "fig7_1N_multirate_std_N", "7b",
        "the multi-rate OSC holds a light 1 N contact (std of the contact force)",
        "holds 1 N (Fig 7b)", K("fig7_force/multirate_1N"), ("force_error_N", "std"),
        FIG7_1N_MAX_STD, "N", extra=_NoContactLoss))
    claims.append(_BoundClaim(
        results, "fig7_1N_conventional_peak_to_peak_N", "7",
        "the conventional OSC cannot hold 1 N (peak-to-peak of the contact force)",
        "nearly impossible to maintain 1 N", K("fig7_force/conventional_1N"),
        ("force_error_N", "peak_to_peak"), FIG7_1N_MIN_CONVENTIONAL_P2P, "N", above=True,
        strict=True))
    if K is not _Same:  # the 8 kHz conventional exists only as the paper's design
        claims.append(_BoundClaim(
            results, "fig7_1N_conventional_8kHz_peak_to_peak_N", "7",
            "the conventional OSC cannot hold 1 N even at 8 kHz (peak-to-peak of the contact "
            "force; controller, plant step, encoders and wrist sensor at 1.25e-4 s)",
            "nearly impossible to maintain 1 N even at 8 kHz", PAPER_8KHZ_RUNS["1N"],
            ("force_error_N", "peak_to_peak"), FIG7_1N_MIN_CONVENTIONAL_P2P, "N", above=True,
            strict=True))
    k10c, k10m = K("fig7_force/conventional_10N"), K("fig7_force/multirate_10N")
    s10c, s10m = _Summary(results, k10c), _Summary(results, k10m)
    conv_std = _Value(s10c, "force_error_N", "std")
    c = _BoundClaim(
        results, "fig7_10N_multirate_std_N", "7d",
        "the multi-rate OSC holds 10 N with less force variation than the conventional OSC "
        "(std of the contact force)", "multi-rate smooth (7d), conventional chatters (7c)",
        k10m, ("force_error_N", "std"), conv_std if conv_std is not None else math.nan, "N",
        strict=True)
    c["evidence"].append(_RunEvidence(k10c, s10c))
    if conv_std is None:
        c["measured"], c["holds"] = c["measured"], None
        c["note"] = "not measured: " + ("; ".join(_Missing(results, (k10c,))) or
                                        f"no force std in {k10c}")
    elif not _Valid(s10c):
        c["holds"] = False
    c["criterion"] = f"{k10m} std < {k10c} std"
    claims.append(c)
    m_p2p = _Value(s10m, "force_error_N", "peak_to_peak")
    bound = FIG7_10N_MIN_P2P_FACTOR * m_p2p if m_p2p is not None else math.nan
    c = _BoundClaim(
        results, "fig7_10N_conventional_peak_to_peak_N", "7c",
        "the conventional OSC chatters at 10 N (peak-to-peak of the contact force)",
        "chattering (Fig 7c), from un-compensated joint friction", k10c,
        ("force_error_N", "peak_to_peak"), bound, "N", above=True)
    c["evidence"].append(_RunEvidence(k10m, s10m))
    c["criterion"] = (f"{k10c} peak_to_peak ≥ {FIG7_10N_MIN_P2P_FACTOR:g} × {k10m} "
                      "peak_to_peak")
    if m_p2p is None:
        c["holds"] = None
        c["note"] = "not measured: " + ("; ".join(_Missing(results, (k10m,))) or
                                        f"no peak-to-peak in {k10m}")
    elif not _Valid(s10m):
        c["holds"] = False
    claims.append(c)
    if K is not _Same:
        k8 = PAPER_8KHZ_RUNS["10N"]
        m_std = _Value(s10m, "force_error_N", "std")
        bound = FIG7_8KHZ_SIMILAR_FACTOR * m_std if m_std is not None else math.nan
        c = _BoundClaim(
            results, "fig7_10N_conventional_8kHz_std_N", "7",
            "at 8 kHz the conventional OSC holds 10 N about as well as the multi-rate OSC "
            "(std of the contact force; the paper's ref [15])",
            "[15] needed 8 kHz for a performance similar to Fig 7d", k8,
            ("force_error_N", "std"), bound, "N")
        c["evidence"].append(_RunEvidence(k10m, s10m))
        c["criterion"] = f"{k8} std ≤ {FIG7_8KHZ_SIMILAR_FACTOR:g} × {k10m} std"
        if m_std is None:
            c["holds"] = None
            c["note"] = "not measured: " + ("; ".join(_Missing(results, (k10m,))) or
                                            f"no force std in {k10m}")
        elif not _Valid(s10m):
            c["holds"] = False
        claims.append(c)
    return claims


def _Fig9Claims(results: Mapping, K: Callable[[str], str]) -> list[dict]:
    """Fig 9: 20 N while moving, the multi-rate OSC against the compliance device."""
    claims = []
    km, kd = K("fig9_contour/multirate"), "fig9_contour/compliance_device"
    sm, sd = _Summary(results, km), _Summary(results, kd)
    rm, rd = _Value(sm, "force_error_N", "rms"), _Value(sd, "force_error_N", "rms")
    ev = [_RunEvidence(km, sm), _RunEvidence(kd, sd)]
    crit = f"{km} force rms ≤ {kd} force rms"
    missing = _Missing(results, (km, kd))
    if rm is None or rd is None:
        why = "; ".join(missing) or "no finite force RMS error in both runs"
        claims.append(_Claim(
            "fig9_multirate_rms_N", "9", "the 7-DOF multi-rate OSC regulates 20 N while moving "
            "at least as well as the 1-DOF compliance device (force RMS error)",
            "similar to the PushCorp module", rm, "N", None, crit, ev, f"not measured: {why}"))
    else:
        claims.append(_Claim(
            "fig9_multirate_rms_N", "9", "the 7-DOF multi-rate OSC regulates 20 N while moving "
            "at least as well as the 1-DOF compliance device (force RMS error)",
            "similar to the PushCorp module", rm, "N",
            bool(rm <= rd and _Valid(sm) and _Valid(sd, DEVICE_OK_STATUSES)), crit, ev,
            f"multi-rate {rm:.4g} N, device {rd:.4g} N"))
    crit = (f"max(rms) / min(rms) ≤ {FIG9_SIMILAR_FACTOR:g} (multi-rate and device "
            "similar)")
    if rd is None:
        why = "; ".join(_Missing(results, (kd,))) or (
            f"no finite force RMS error (status {sd.get('status')}: {sd.get('message', '')})"
            if sd else "absent")
        claims.append(_Claim(
            "fig9_device_rms_N", "9", "the compliance device's force RMS error while moving "
            "(20 N), similar to the multi-rate OSC's", "similar force tracking errors",
            None, "N", None, crit, ev, f"not measured: {why}"))
    else:
        holds = None if rm is None else bool(
            max(rm, rd) / max(min(rm, rd), 1e-12) <= FIG9_SIMILAR_FACTOR
            and _Valid(sm) and _Valid(sd, DEVICE_OK_STATUSES))
        claims.append(_Claim(
            "fig9_device_rms_N", "9", "the compliance device's force RMS error while moving "
            "(20 N), similar to the multi-rate OSC's", "similar force tracking errors",
            rd, "N", holds, crit, ev,
            "" if rm is not None else "multi-rate run not measured: similarity not decided"))
    return claims


def _SanityClaims(results: Mapping, K: Callable[[str], str]) -> list[dict]:
    """Sanity rows: exact model, no friction, ideal sensors."""
    claims = []
    for name, key in (("multirate", "fig4_line/multirate_ideal"),
                      ("conventional", "fig4_line/conventional_ideal")):
        claims.append(_BoundClaim(
            results, f"sanity_ideal_{name}_max_mm", "sanity",
            f"with an exact model, no friction and ideal sensors the {name} OSC tracks the "
            "Fig 4 line (max position error)", "the double integrator of the paper: ~0",
            key, ("position_error_mm", "max"), SANITY_MAX_MM, "mm"))
    return claims


def _Same(key: str) -> str:
    """The tuned runs: every key as it is."""
    return key


def _Paper(key: str) -> str:
    """The paper's designs: a tuned run's key → its paper twin (PAPER_RUNS), else itself."""
    return PAPER_RUNS.get(key, key)


def _AllClaims(results: Mapping, K: Callable[[str], str]) -> list[dict]:
    return [*_Fig3cClaims(results, K), *_Fig4Claims(results, K), *_Fig5Claims(results, K),
            *_Fig6Claims(results, K), *_Fig7Claims(results, K), *_Fig9Claims(results, K),
            *_SanityClaims(results, K)]


def _Runs(claim: Mapping) -> list[str]:
    return [ev["run"] for ev in claim.get("evidence", [])]


def MakeClaims(results: Mapping) -> list[dict]:
    """The claims of Section III, measured from the run summaries in `results`: judged on
    the paper's designs, the tuned twins' measure beside them (module docstring).

    Args:
        results: run key `"<file stem>/<scenario>"` → summary dict (`runner.Run`'s
            `summary`, or the device benchmark's); absent or `status: not_run` → unmeasured.

    Returns:
        One dict per id of `CLAIM_IDS`, in that order, each with `tuned` (or None).
    """
    paper = _AllClaims(results, _Paper)
    tuned = {c["id"]: c for c in _AllClaims(results, _Same)}
    for c in paper:
        t = tuned.get(c["id"])
        c["design"] = "paper"
        c["tuned"] = None if t is None or _Runs(t) == _Runs(c) else {
            "measured": t["measured"], "measured_encoder": t["measured_encoder"],
            "holds": t["holds"], "criterion": t["criterion"], "note": t["note"],
            "runs": _Runs(t)}
    return paper
