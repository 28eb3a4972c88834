"""PNG plots of a run, laid out like the paper's figures."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def PlotJointErrors(path: Path, t, q_desired, q, title: str) -> None:
    fig, ax = plt.subplots(figsize=(7, 3.5))
    for j in range(q.shape[1]):
        ax.plot(t, (q_desired[:, j] - q[:, j]) * 1e3, label=f"joint {j + 1}", lw=0.9)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("joint error [mrad]")
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend(ncol=4, fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def PlotTaskErrors(path: Path, t, p_desired, p, title: str, p_encoder=None) -> None:
    """x/y/z tool-tip errors: the true tip, and (dashed) the tip the encoders see."""
    fig, axes = plt.subplots(3, 1, figsize=(7, 5.5), sharex=True)
    for i, name in enumerate("xyz"):
        axes[i].plot(t, (p_desired[:, i] - p[:, i]) * 1e3, lw=0.9, label="true tool tip")
        if p_encoder is not None:
            axes[i].plot(t, (p_desired[:, i] - p_encoder[:, i]) * 1e3, lw=0.8, ls="--",
                         label="as the encoders see it")
        axes[i].set_ylabel(f"{name} error [mm]")
        axes[i].grid(alpha=0.3)
    if p_encoder is not None:
        axes[0].legend(fontsize=7, loc="upper right")
    axes[-1].set_xlabel("time [s]")
    axes[0].set_title(title)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def PlotForce(path: Path, t, f_desired, f_contact, f_measured, title: str) -> None:
    """Force along the commanded direction: desired, wrist sensor, and the true contact force
    (f_contact None: not known, e.g. a run against the robot over LCM)."""
    mag = np.linalg.norm(f_desired[:, :3], axis=1)
    d = f_desired[np.argmax(mag), :3] / max(np.max(mag), 1e-12) if mag.max() > 0 else np.eye(3)[0]
    fig, ax = plt.subplots(figsize=(7, 3.2))
    ax.plot(t, f_measured[:, :3] @ d, lw=0.6, alpha=0.6, label="wrist sensor")
    if f_contact is not None:
        ax.plot(t, f_contact[:, :3] @ d, lw=1.0, label="contact (truth)")
    ax.plot(t, f_desired[:, :3] @ d, "k--", lw=1.0, label="desired")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("force along command [N]")
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
