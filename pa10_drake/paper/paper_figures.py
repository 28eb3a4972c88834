"""The paper study's figures, laid out like the paper's (Figs 3c, 4, 5, 6, 7, 9), from the runs'
logs (`reproduction.MakeFigures`)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from pa10_drake.paper.paper_experiments import DEVICE_KEY, EXPERIMENTS

FIGURE_CAPTIONS = {
    "fig3c": "Fig 3c — joint tracking errors, independent joint PID (IJC) vs computed torque "
             "(CT) with the identified model (last panel: per-joint RMS and IJC / CT)",
    "fig4": "Fig 4 — tool-tip x/y/z errors on the 0.2 m line in +y: (I) conventional OSC, "
            "(II) multi-rate OSC, as the paper wrote them and as tuned (each column on its "
            "own scale)",
    "fig5": "Fig 5 — star trajectory (multi-rate OSC, tuned; the paper's design dashed): (a) "
            "low speed and (b) high speed paths, (c) low and (d) high speed errors",
    "fig6": "Fig 6 — two null-space sinusoids on joint 1 (multi-rate OSC, tuned; the paper's "
            "design dashed): q1, x/y/z errors",
    "fig7": "Fig 7 — contact force along x, 1 N and 10 N: the conventional OSC as the paper "
            "wrote it (eq 16) at 1 and 8 kHz and tuned, the multi-rate OSC as written and "
            "tuned",
    "fig9": "Fig 9 — 20 N against the wall while moving 0.2 m along it: multi-rate OSC (tuned "
            "and as written) vs the 1-DOF compliance device",
}


def _Plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _Missing(ax, key: str) -> None:
    ax.text(0.5, 0.5, f"{key}: not run", ha="center", va="center", transform=ax.transAxes,
            color="0.4")


def _Has(logs: dict, key: str, *fields) -> bool:
    d = logs.get(key) or {}
    return len(d.get("t", [])) > 1 and all(f in d for f in fields)


def _Legend(ax, **kwargs) -> None:
    if ax.get_legend_handles_labels()[0]:
        ax.legend(**kwargs)


def _Save(fig, path: Path) -> None:
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    _Plt().close(fig)


def PlotFig3c(path: Path, logs: dict) -> None:
    plt = _Plt()
    keys = {"IJC": "fig3c_joint_tracking/ijc", "CT": "fig3c_joint_tracking/computed_torque"}
    fig, axes = plt.subplots(4, 2, figsize=(9, 8))
    axes = axes.ravel()
    for j in range(1, 7):
        axes[j].sharex(axes[0])
    rms = {}
    for label, key in keys.items():
        if not _Has(logs, key, "desired_state", "true_state"):
            continue
        d = logs[key]
        e = (d["desired_state"][:, :7] - d["true_state"][:, :7]) * 1e3
        rms[label] = np.sqrt(np.mean(e**2, axis=0))
        for j in range(7):
            axes[j].plot(d["t"], e[:, j], lw=0.8, label=label)
    for j in range(7):
        axes[j].set_ylabel(f"joint {j + 1} [mrad]")
        axes[j].grid(alpha=0.3)
    _Legend(axes[0], fontsize=8)
    axes[6].set_xlabel("time [s]")
    axes[5].set_xlabel("time [s]")
    width = 0.4
    for i, (label, r) in enumerate(rms.items()):
        axes[7].bar(np.arange(1, 8) + (i - 0.5) * width, r, width, label=label)
    if len(rms) == 2:  # IJC / CT per joint above each pair
        for j, ratio in enumerate(rms["IJC"] / np.maximum(rms["CT"], 1e-12)):
            axes[7].annotate(f"{ratio:.2g}×", (j + 1, max(rms["IJC"][j], rms["CT"][j])),
                             ha="center", va="bottom", fontsize=7)
    axes[7].set_xlabel("joint")
    axes[7].set_ylabel("RMS error [mrad]")
    axes[7].grid(alpha=0.3)
    if not rms:
        _Missing(axes[7], "fig3c")
    fig.suptitle(FIGURE_CAPTIONS["fig3c"], fontsize=9)
    _Save(fig, path)


def _TaskError(d: dict) -> np.ndarray:
    return (d["pose_desired"][:, :3] - d["tip_position"]) * 1e3


def PlotFig4(path: Path, logs: dict) -> None:
    plt = _Plt()
    cols = {"(I) conventional, paper's": "fig4_line/conventional_paper",
            "(II) multi-rate, paper's": "fig4_line/multirate_paper",
            "(I) conventional, tuned": "fig4_line/conventional",
            "(II) multi-rate, tuned": "fig4_line/multirate"}
    fig, axes = plt.subplots(3, len(cols), figsize=(14, 6.5), sharex=True)
    for c, (label, key) in enumerate(cols.items()):
        axes[0, c].set_title(label, fontsize=10)
        if not _Has(logs, key, "pose_desired", "tip_position"):
            for r in range(3):
                _Missing(axes[r, c], key)
            continue
        d = logs[key]
        e = _TaskError(d)
        for r in range(3):
            axes[r, c].plot(d["t"], e[:, r], lw=0.9, color=f"C{c}")
    for r, name in enumerate("xyz"):
        axes[r, 0].set_ylabel(f"({'bcd'[r]}) {name} error [mm]")
        for c in range(len(cols)):
            axes[r, c].grid(alpha=0.3)
    for c in range(len(cols)):
        axes[2, c].set_xlabel("time [s]")
    fig.suptitle(FIGURE_CAPTIONS["fig4"], fontsize=9)
    _Save(fig, path)


def PlotFig5(path: Path, logs: dict) -> None:
    plt = _Plt()
    keys = {"low": "fig5_star/multirate_low_speed", "high": "fig5_star/multirate_high_speed"}
    fig, axes = plt.subplots(2, 2, figsize=(9, 7))
    for c, (speed, key) in enumerate(keys.items()):
        ax_p, ax_e = axes[0, c], axes[1, c]
        ax_p.set_title(f"({'ab'[c]}) {speed}-speed path (y–z plane)", fontsize=10)
        ax_e.set_title(f"({'cd'[c]}) {speed}-speed position errors", fontsize=10)
        if not _Has(logs, key, "pose_desired", "tip_position"):
            _Missing(ax_p, key)
            _Missing(ax_e, key)
            continue
        d = logs[key]
        ax_p.plot(d["pose_desired"][:, 1], d["pose_desired"][:, 2], "k--", lw=0.8,
                  label="desired")
        ax_p.plot(d["tip_position"][:, 1], d["tip_position"][:, 2], lw=0.9, label="measured")
        ax_p.set_xlabel("y [m]")
        ax_p.set_ylabel("z [m]")
        ax_p.set_aspect("equal", adjustable="datalim")
        _Legend(ax_p, fontsize=8)
        e = _TaskError(d)
        for i, name in enumerate("xyz"):
            ax_e.plot(d["t"], e[:, i], lw=0.8, label=name)
        paper = key.replace("multirate_", "multirate_paper_")
        if _Has(logs, paper, "pose_desired", "tip_position"):
            dp = logs[paper]
            ax_p.plot(dp["tip_position"][:, 1], dp["tip_position"][:, 2], lw=0.7, ls="--",
                      color="0.5", label="paper's design")
            ep = _TaskError(dp)
            for i, name in enumerate("xyz"):
                ax_e.plot(dp["t"], ep[:, i], lw=0.6, ls="--", color=f"C{i}", alpha=0.6)
        ax_e.set_xlabel("time [s]")
        ax_e.set_ylabel("error [mm]")
        _Legend(ax_e, fontsize=8, ncol=3)
        for ax in (ax_p, ax_e):
            ax.grid(alpha=0.3)
    fig.suptitle(FIGURE_CAPTIONS["fig5"], fontsize=9)
    _Save(fig, path)


def PlotFig6(path: Path, logs: dict) -> None:
    plt = _Plt()
    keys = {"null (a)": ("fig6_null_space/multirate_null_a", "-", "C0"),
            "null (b)": ("fig6_null_space/multirate_null_b", "-", "C1"),
            "null (a), paper's": ("fig6_null_space/multirate_paper_null_a", "--", "C0"),
            "null (b), paper's": ("fig6_null_space/multirate_paper_null_b", "--", "C1")}
    fig, axes = plt.subplots(4, 1, figsize=(8, 8), sharex=True)
    for label, (key, ls, color) in keys.items():
        if not _Has(logs, key, "pose_desired", "tip_position", "true_state"):
            continue
        d = logs[key]
        axes[0].plot(d["t"], d["true_state"][:, 0], lw=0.9, ls=ls, color=color, label=label)
        e = _TaskError(d)
        for i in range(3):
            axes[i + 1].plot(d["t"], e[:, i], lw=0.8, ls=ls, color=color, label=label)
    axes[0].set_ylabel("q1 [rad]")
    for i, name in enumerate("xyz"):
        axes[i + 1].set_ylabel(f"{name} error [mm]")
    for ax in axes:
        ax.grid(alpha=0.3)
    _Legend(axes[0], fontsize=8)
    axes[-1].set_xlabel("time [s]")
    fig.suptitle(FIGURE_CAPTIONS["fig6"], fontsize=9)
    _Save(fig, path)


def _ForceAlong(d: dict, contact_key="contact_wrench", measured_key="measured_wrench"):
    """(f_contact, f_desired, f_measured) along the commanded force direction [N]."""
    fd = d["force_desired"][:, :3]
    mag = np.linalg.norm(fd, axis=1)
    u = fd[np.argmax(mag)] / mag.max() if mag.max() > 0 else np.array([1.0, 0.0, 0.0])
    meas = d[measured_key][:, :3] @ u if measured_key in d else None
    return d[contact_key][:, :3] @ u, fd @ u, meas


def PlotFig7(path: Path, logs: dict) -> None:
    plt = _Plt()
    cols = (("conventional_paper", "conventional, eq 16, 1 kHz"),
            ("conventional_paper_8kHz", "conventional, eq 16, 8 kHz"),
            ("conventional", "conventional, tuned"),
            ("multirate_paper", "multi-rate, paper's"),
            ("multirate", "multi-rate, tuned"))
    fig, axes = plt.subplots(2, len(cols), figsize=(16, 6), sharex=True)
    for r, target in enumerate(("1N", "10N")):
        for c, (ctrl, words) in enumerate(cols):
            key = f"fig7_force/{ctrl}_{target}"
            ax = axes[r, c]
            ax.set_title(f"{target[:-1]} N — {words}", fontsize=9)
            ax.grid(alpha=0.3)
            if not _Has(logs, key, "force_desired", "contact_wrench"):
                _Missing(ax, key)
                continue
            d = logs[key]
            f, fd, fm = _ForceAlong(d)
            if fm is not None:
                ax.plot(d["t"], fm, lw=0.5, alpha=0.5, label="wrist sensor")
            ax.plot(d["t"], f, lw=0.9, label="contact (truth)")
            ax.plot(d["t"], fd, "k--", lw=0.9, label="desired")
            ax.set_ylabel("force along x [N]")
            top = float(np.max(np.abs(fd))) if len(fd) else 1.0
            ax.set_ylim(-0.5 * top, 2.5 * top)
    _Legend(axes[0, 0], fontsize=7)
    for c in range(len(cols)):
        axes[1, c].set_xlabel("time [s]")
    fig.suptitle(FIGURE_CAPTIONS["fig7"], fontsize=9)
    _Save(fig, path)


def PlotFig9(path: Path, logs: dict, summaries: dict) -> None:
    plt = _Plt()
    fig, axes = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    series = (("multi-rate OSC (PA10)", "fig9_contour/multirate", "contact_wrench", "C0", 1.0),
              ("multi-rate OSC, paper's (PA10)", "fig9_contour/multirate_paper",
               "contact_wrench", "C2", 0.6),
              ("conventional OSC (PA10)", "fig9_contour/conventional", "contact_wrench", "0.6",
               0.6),
              ("compliance device", DEVICE_KEY, "contact_force", "C3", 1.0))
    drawn_desired = False
    for label, key, field, color, lw in series:
        if not _Has(logs, key, "force_desired", field):
            continue
        d = logs[key]
        t_c = summaries.get(key, {}).get("contact_time_s")
        if t_c is None and "contact_time" in d:
            t_c = float(d["contact_time"][-1, 0])
        t_c = float(t_c or 0.0)
        t = d["t"] - max(t_c, 0.0)
        f, fd, _ = _ForceAlong(d, contact_key=field, measured_key="")
        axes[0].plot(t, f, lw=lw, color=color, label=label)
        axes[1].plot(t, fd - f, lw=lw, color=color, label=label)
        if not drawn_desired:
            axes[0].plot(t, fd, "k--", lw=0.8, label="desired")
            drawn_desired = True
    axes[0].set_ylabel("contact force along y [N]")
    axes[1].set_ylabel("force error [N]")
    axes[1].set_xlabel("time since contact [s]")
    for ax in axes:
        ax.grid(alpha=0.3)
        _Legend(ax, fontsize=7)
    axes[0].set_ylim(-5, 35)
    axes[1].set_ylim(-6, 6)
    fig.suptitle(FIGURE_CAPTIONS["fig9"], fontsize=9)
    _Save(fig, path)


def LoadLogs(out: Path) -> dict:
    """Every run's logs back from OUT/runs/<file>_<scenario>/log.npz."""
    logs = {}
    for exp in EXPERIMENTS:
        path = out / "runs" / f"{exp.file}_{exp.name}" / "log.npz"
        if path.exists():
            with np.load(path) as data:
                logs[exp.key] = {k: data[k] for k in data.files}
    return logs


def MakeFigures(out: Path, logs: dict, summaries: dict) -> dict:
    """All paper figures; returns caption → file name."""
    figures = {}
    for name, plot in (("fig3c", PlotFig3c), ("fig4", PlotFig4), ("fig5", PlotFig5),
                       ("fig6", PlotFig6), ("fig7", PlotFig7)):
        plot(out / f"{name}.png", logs)
        figures[FIGURE_CAPTIONS[name]] = f"{name}.png"
    PlotFig9(out / "fig9.png", logs, summaries)
    figures[FIGURE_CAPTIONS["fig9"]] = "fig9.png"
    return figures
