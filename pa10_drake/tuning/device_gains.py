"""The device's force-PI gains by grid search (how its defaults were chosen)."""

from __future__ import annotations

import dataclasses
import math

from pa10_drake.baselines.compliance_device.device_config import ComplianceDevice, NominalDuration
from pa10_drake.truth.wall import WallConfig


def RunDevice(config: ComplianceDevice, *, duration: float, meshcat=None, out_dir=None) -> dict:
    """One device run through the project's `Run` (its wall compliance and load cell as the
    scenario's); returns the summary, with the logs under "logs"."""
    from pa10_drake.scenario.scenario import Scenario
    from pa10_drake.simulation.runner import Run
    from pa10_drake.truth.robot import RobotConfig

    w = config.wall
    robot = RobotConfig(wall=WallConfig(stiffness=w.stiffness, dissipation=w.dissipation,
                                        friction=w.friction), ft_sensor=config.load_cell)
    result = Run(scenario=Scenario(controller=config, robot=robot), duration=duration,
                 meshcat=meshcat, out_dir=out_dir, label="compliance_device")
    return dict(result.summary, logs=result.logs)


def TuneComplianceDevice(
    config: ComplianceDevice,
    *,
    kp_values: tuple[float, ...] = (0.0, 1.0, 2.0, 4.0, 8.0),
    ki_values: tuple[float, ...] = (20.0, 40.0, 80.0, 160.0, 320.0),
    wall_tilts: tuple[float, ...] = (0.0, 0.005),
    duration: float | None = None,
) -> dict:
    """Grid search of the force PI (k_p, k_i): min force RMS error with no contact loss.

    Each candidate runs `config` with its gains on each wall in `wall_tilts` (yaw added to
    `config.wall.rpy[2]` [rad]: 0.005 rad makes the face recede 1 mm over a 0.2 m move, the
    order of a hand-aligned workpiece, so that the stage must slide through its seal
    friction), for `duration` [s] (default: to the middle of the carrier move, past its
    peak speed). The score of a candidate is its worst RMS error over the walls.

    Returns:
        {"force_kp", "force_ki", "score", "duration", "table": [{kp, ki, score, rms (one
        per tilt), mean, peak_to_peak, contact_loss_fraction, status}, …]}; the best gains
        are None when no candidate keeps contact on every wall.
    """
    if duration is None:
        duration = NominalDuration(config, hold=0.0) - 0.5 * config.motion_duration
    walls = []
    for tilt in wall_tilts:
        rpy = [config.wall.rpy[0], config.wall.rpy[1], config.wall.rpy[2] + float(tilt)]
        walls.append(dataclasses.replace(config.wall, rpy=rpy))
    table = []
    for kp in kp_values:
        for ki in ki_values:
            row = {
                "kp": float(kp),
                "ki": float(ki),
                "rms": [],
                "mean": [],
                "peak_to_peak": [],
                "contact_loss_fraction": [],
                "status": [],
            }
            for wall in walls:
                candidate = dataclasses.replace(
                    config, force_kp=float(kp), force_ki=float(ki), wall=wall
                )
                result = RunDevice(candidate, duration=duration)
                m = result["force_error_N"]
                for key in ("rms", "mean", "peak_to_peak", "contact_loss_fraction"):
                    row[key].append(m[key])
                row["status"].append(result["status"])
            ok = all(st == "ok" for st in row["status"]) and all(map(math.isfinite, row["rms"]))
            row["score"] = max(row["rms"]) if ok else math.inf
            table.append(row)
    best = min(table, key=lambda r: r["score"])
    found = math.isfinite(best["score"])
    return {
        "force_kp": best["kp"] if found else None,
        "force_ki": best["ki"] if found else None,
        "score": best["score"],
        "duration": duration,
        "table": table,
    }
