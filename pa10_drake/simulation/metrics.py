"""Summary metrics computed from a run's logs (pure NumPy on the logged arrays)."""

from __future__ import annotations

import numpy as np

N = 7


def _Stats(x: np.ndarray) -> dict:
    if x.size == 0:
        return {"rms": float("nan"), "max": float("nan"), "final": float("nan")}
    return {"rms": float(np.sqrt(np.mean(x**2))), "max": float(np.max(np.abs(x))),
            "final": float(np.abs(x[-1]))}


def JointErrorMetrics(t, q_desired, q) -> dict:
    """joint_error_mrad: rms over all joints and samples, max |e|, final max |e|, and per
    joint its RMS and max |e| (mrad)."""
    e = (q_desired - q) * 1e3
    out = {
        "rms": float(np.sqrt(np.mean(e**2))) if e.size else float("nan"),
        "max": float(np.max(np.abs(e))) if e.size else float("nan"),
        "final": float(np.max(np.abs(e[-1]))) if e.size else float("nan"),
        "per_joint_rms": [float(x) for x in np.sqrt(np.mean(e**2, axis=0))] if e.size else [],
        "per_joint_max": [float(x) for x in np.max(np.abs(e), axis=0)] if e.size else [],
    }
    return out


def RotationAngle(R_a: np.ndarray, R_b: np.ndarray) -> float:
    """Angle of R_a R_bᵀ [rad]."""
    c = (np.trace(R_a @ R_b.T) - 1.0) / 2.0
    return float(np.arccos(np.clip(c, -1.0, 1.0)))


def TaskErrorMetrics(t, p_desired, p, R_desired, R, motion_mask, window) -> dict:
    """position_error_mm over the window (only motion-controlled axes count), orientation."""
    sel = (t >= window[0]) & (t <= window[1])
    e = (p_desired - p) * motion_mask
    e_norm = np.linalg.norm(e, axis=1) * 1e3
    ang = np.array([RotationAngle(Rd, Ra) for Rd, Ra in zip(R_desired, R)]) * 1e3
    pos = _Stats(e_norm[sel])
    pos["per_axis_rms"] = [float(x) for x in np.sqrt(np.mean((e[sel] * 1e3) ** 2, axis=0))] \
        if sel.any() else []
    pos["per_axis_max"] = [float(x) for x in np.max(np.abs(e[sel] * 1e3), axis=0)] \
        if sel.any() else []
    o = _Stats(ang[sel])
    return {"position_error_mm": pos,
            "orientation_error_mrad": {"rms": o["rms"], "max": o["max"]}}


def ForceErrorMetrics(t, f_desired, f_contact, window, contact_time=None) -> dict:
    """force_error_N over the regulation window, along the commanded force direction.

    With `contact_time` [s] also `rms_from_contact`: the tracking RMS of the same error from
    contact to the window's end — the approach's impact, the set-point ramp and its settling
    included, which the window (contact + ramp + settle to the end) leaves out (NaN without
    contact)."""
    sel = (t >= window[0]) & (t <= window[1])
    if not sel.any():
        nan = float("nan")
        out = {"mean": nan, "std": nan, "peak_to_peak": nan, "contact_loss_fraction": nan,
               "rms": nan, "window_s": [float(window[0]), float(window[1])]}
        if contact_time is not None:
            out["rms_from_contact"] = ForceTrackingRms(t, f_desired, f_contact, contact_time,
                                                       window[1])
        return out
    fd = f_desired[sel, :3]
    mag = np.linalg.norm(fd, axis=1)
    d = fd[np.argmax(mag)] / max(np.max(mag), 1e-12)
    f_along = f_contact[sel, :3] @ d
    err = fd @ d - f_along
    out = {
        "mean": float(np.mean(err)),
        "std": float(np.std(f_along)),
        "rms": float(np.sqrt(np.mean(err**2))),
        "peak_to_peak": float(np.ptp(f_along)),
        "contact_loss_fraction": float(np.mean(np.linalg.norm(f_contact[sel, :3], axis=1) < 1e-3)),
        "window_s": [float(window[0]), float(window[1])],
    }
    if contact_time is not None:
        out["rms_from_contact"] = ForceTrackingRms(t, f_desired, f_contact, contact_time,
                                                   window[1])
    return out


def ForceTrackingRms(t, f_desired, f_contact, start: float, end: float) -> float:
    """RMS of (F_d − F)·d over start ≤ t ≤ end [N], d the unit direction of the largest
    commanded force in that span (NaN if the span is empty, has no commanded force, or
    `start` is negative: no contact)."""
    sel = (t >= start) & (t <= end)
    if start < 0 or not sel.any():
        return float("nan")
    fd = f_desired[sel, :3]
    mag = np.linalg.norm(fd, axis=1)
    if not np.max(mag) > 0:
        return float("nan")
    d = fd[np.argmax(mag)] / np.max(mag)
    # e = (F_d − F_contact)·d, every sample from contact on (ramp and settling included)
    err = (fd - f_contact[sel, :3]) @ d
    return float(np.sqrt(np.mean(err**2)))


def TorqueMetrics(t: np.ndarray, tau: np.ndarray, tau_max: np.ndarray) -> dict:
    """torque: how the commanded joint torque behaved — per joint and for the worst joint.

    - `saturated_fraction`: share of logged samples with |τ| at its limit (≥ τ_max − 1e-9);
    - `rate_rms` [N·m/s]: RMS of Δτ/Δt between logged samples (a gear train pays for it);
    - `sign_flip_fraction`: share of consecutive samples whose torque changes sign (chatter);
    - `max_abs` [N·m]: largest |τ|.
    `worst` names the joint with the largest saturated fraction (ties: largest rate RMS).
    """
    n = tau.shape[1] if tau.ndim == 2 else len(tau_max)
    if len(t) < 2:
        nan = [float("nan")] * n
        return {"saturated_fraction": nan, "rate_rms": nan, "sign_flip_fraction": nan,
                "max_abs": nan, "worst": None}
    saturated = np.abs(tau) >= np.asarray(tau_max) - 1e-9
    dt = np.diff(t)[:, None]
    rate = np.diff(tau, axis=0) / np.where(dt > 0, dt, np.nan)
    rate_rms = np.sqrt(np.nanmean(rate**2, axis=0))
    flips = np.mean(np.sign(tau[1:]) * np.sign(tau[:-1]) < 0, axis=0)
    sat = saturated.mean(axis=0)
    j = int(np.lexsort((rate_rms, sat))[-1])
    return {
        "saturated_fraction": [float(x) for x in sat],
        "rate_rms": [float(x) for x in rate_rms],
        "sign_flip_fraction": [float(x) for x in flips],
        "max_abs": [float(x) for x in np.max(np.abs(tau), axis=0)],
        "worst": {"joint": j + 1, "saturated_fraction": float(sat[j]),
                  "rate_rms": float(rate_rms[j]), "sign_flip_fraction": float(flips[j]),
                  "max_abs": float(np.max(np.abs(tau[:, j])))},
    }
