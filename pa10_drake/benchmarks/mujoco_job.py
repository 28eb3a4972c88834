"""The comparable job in MuJoCo: what a user would pick instead, run side by side with the
project's own in `scripts/benchmark.py` (section `mujoco`, docs/benchmarks.md).

The arm is the truth's own (`mujoco_model.MjcfFromUrdf`: `models/pa10.urdf`, MuJoCo's implicit
Coulomb + viscous joint friction at the truth's levels). The controller is the multi-rate
scheme of the paper written the way a MuJoCo user writes it (mjctrl's `opspace.py`: Λ from
`mj_solveM`, J from `mj_jacSite`, a null-space posture), in Python at 500 Hz / 2 kHz:

    outer (every Δt):  τ_OSC = Jᵀ Λ (u − J̇ q̇) + Jᵀ F_s + C + G
                               + (I − Jᵀ J̄ᵀ)(−K_nD q̇ − K_nP (q − q₀)),
                       u = K_mp e + K_md ė + ẍ_d (position and rotation errors),
                       q̈_ref = M⁻¹ (τ_OSC − C − G − Jᵀ F_s)   (model integration, eq 20)
    inner (every δt):  q̇_ref = q̇_k + q̈_ref (t − t_k),  e_v = q̇_ref − q̇,  ∫e_v,
                       τ = M (q̈_ref + K_P e_v + K_I ∫e_v) + C + G + Jᵀ F_s + τ̂_f(q̇_ref)

on a controller model of its own (every mass +10 %, no friction) evaluated at the encoder
state (quantised 1.5e-5 rad, backward-differenced, 200 Hz low-pass), τ̂_f = 0.7 (F_c tanh(q̇/0.01)
+ σ2 q̇). Experiment "free" (like Fig 4): the tip 0.2 m along +y with the quintic law in 2 s
after 0.3 s, held to 3.3 s. Experiment "contact" (like Fig 7): a wall 1 mm beyond the tip,
approached at 2 mm/s from 0.2 s; contact latched after 3 samples above 0.3 N; then 1 N for
3.5 s, a 0.5 s ramp to 10 N, held to 9 s (force PI with anti-windup, K_FP 0.1, K_FI 1,
K_FV 70 on x).

It is a comparable job, not the same one (no drive elasticity, LuGre, F/T electronics, safety
monitor or logs at 500 Hz): read its real-time factor as the yardstick of a run measured in
the same session, not as physics against physics.

    result = RunMujocoJob("free")     # {"rtf", "cpu_rtf", "outer_tick_us", ..., "metrics"}
"""

from __future__ import annotations

import math
import time
from dataclasses import asdict, dataclass

import numpy as np

from pa10_drake.benchmarks.mujoco_model import MjcfFromUrdf
from pa10_drake.truth.friction import PA10_COULOMB, PA10_VISCOUS

Q0 = np.array([0.0, 0.5, 0.0, 1.2, 0.0, 0.9, 0.0])  # [rad] the start pose
TIP_RADIUS = 0.01  # [m] the probe sphere (models/pa10.urdf)


@dataclass
class MujocoJobConfig:
    """The job's settings (module docstring)."""

    time_step: float = 5e-4  # [s] MuJoCo's step
    outer_hz: float = 500.0  # [Hz] the OSC and model integration
    inner_hz: float = 2000.0  # [Hz] the joint-velocity PI
    kp_motion: float = 4000.0  # [1/s²]
    kd_motion: float = 120.0  # [1/s]
    kp_inner: float = 200.0  # [1/s]
    ki_inner: float = 1e4  # [1/s²]
    kp_null: float = 20.0  # [N·m/rad]
    kd_null: float = 2.0  # [N·m·s/rad]
    force_gains: tuple = (0.1, 1.0, 70.0)  # K_FP [1], K_FI [1/s], K_FV [N·s/m]
    model_mass_scale: float = 1.1  # [-] the controller model's masses
    encoder_resolution: float = 1.5e-5  # [rad]
    velocity_cutoff_hz: float = 200.0  # [Hz]
    friction_feedforward: float = 0.7  # [-] × the joint friction
    gap: float = 1e-3  # [m] wall beyond the tip at the start (contact)
    approach_speed: float = 2e-3  # [m/s]


def _Quintic(t: float, T: float) -> tuple[float, float, float]:
    s = min(max(t / T, 0.0), 1.0)
    return (10 * s**3 - 15 * s**4 + 6 * s**5, (30 * s**2 - 60 * s**3 + 30 * s**4) / T,
            (60 * s - 180 * s**2 + 120 * s**3) / T**2)


class _Encoders:
    """q̃ = res·round(q/res), ṽ ← ṽ + a ((q̃ − q̃_prev)/T − ṽ), a = 1 − exp(−2π f_c T)."""

    def __init__(self, period: float, resolution: float, cutoff_hz: float):
        self._T, self._res = period, resolution
        self._a = 1.0 - math.exp(-2.0 * math.pi * cutoff_hz * period)
        self._prev = None
        self._v = np.zeros(7)

    def Read(self, q):
        q_tilde = np.round(q / self._res) * self._res
        if self._prev is None:
            self._prev = q_tilde
        self._v += self._a * ((q_tilde - self._prev) / self._T - self._v)
        self._prev = q_tilde
        return q_tilde, self._v.copy()


class _ControllerModel:
    """Everything the controller takes from its own MjModel at the measured state: M⁻¹, M x,
    C + G, J, J̇ (at the tip site), the tip pose."""

    def __init__(self, mujoco, model):
        self.mj, self.m = mujoco, model
        self.d = mujoco.MjData(model)
        self.site = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, "tip")
        self.body = model.site_bodyid[self.site]
        self.J = np.zeros((6, 7))
        self.Jdot = np.zeros((6, 7))
        self.M_inv = np.zeros((7, 7))
        self._I = np.eye(7)
        self._quat = np.zeros(4)
        self._conj = np.zeros(4)
        self._err = np.zeros(4)
        self._rv = np.zeros(3)

    def Update(self, q, v):
        mj, m, d = self.mj, self.m, self.d
        d.qpos[:], d.qvel[:] = q, v
        mj.mj_fwdPosition(m, d)  # kinematics, composite inertia, M factored
        mj.mj_fwdVelocity(m, d)  # velocity kinematics, C + G (qfrc_bias)
        mj.mj_jacSite(m, d, self.J[:3], self.J[3:], self.site)
        mj.mj_jacDot(m, d, self.Jdot[:3], self.Jdot[3:], d.site_xpos[self.site], self.body)
        mj.mj_solveM(m, d, self.M_inv, self._I)

    def tip(self):
        return self.d.site_xpos[self.site]

    def RotationError(self, quat_desired):
        """ω-form error of the tip's orientation to `quat_desired` [rad]."""
        mj = self.mj
        mj.mju_mat2Quat(self._quat, self.d.site_xmat[self.site])
        mj.mju_negQuat(self._conj, self._quat)
        mj.mju_mulQuat(self._err, quat_desired, self._conj)
        mj.mju_quat2Vel(self._rv, self._err, 1.0)
        return self._rv

    def MassTimes(self, x):
        out = np.zeros(7)
        self.mj.mj_mulM(self.m, self.d, out, x)
        return out

    def MassSolve(self, x):
        out = np.zeros((1, 7))
        self.mj.mj_solveM(self.m, self.d, out, x.reshape(1, 7))
        return out[0]


def _Osc(cm, cfg, v, x_d, v_d, a_d, quat_d, q, selection=None, u_force=None, F_s=None):
    """τ_OSC of the module docstring and the task error."""
    J, M_inv = cm.J, cm.M_inv
    # Λ = (J M⁻¹ Jᵀ)⁻¹
    Lambda = np.linalg.inv(J @ M_inv @ J.T)
    e = np.empty(6)
    e[:3] = x_d - cm.tip()
    e[3:] = cm.RotationError(quat_d)
    e_dot = -(J @ v)
    e_dot[:3] += v_d
    u = cfg.kp_motion * e + cfg.kd_motion * e_dot
    u[:3] += a_d
    if selection is not None:
        u = (np.eye(6) - selection) @ u + selection @ u_force
    F = Lambda @ (u - cm.Jdot @ v)
    if F_s is not None:
        F += F_s
    J_bar = M_inv @ J.T @ Lambda
    tau_null = -cfg.kd_null * v - cfg.kp_null * (q - Q0)
    N = np.eye(7) - J.T @ J_bar.T
    return J.T @ F + cm.d.qfrc_bias + N @ tau_null, e


def _ContactForceX(mujoco, m, d) -> float:
    """The force the tool applies on the wall along world x (sum over the contacts)."""
    f6 = np.zeros(6)
    fx = 0.0
    for i in range(d.ncon):
        mujoco.mj_contactForce(m, d, i, f6)
        fx += d.contact[i].frame.reshape(3, 3)[:, 0] @ f6[:3]
    return fx


def RunMujocoJob(experiment: str, cfg: MujocoJobConfig | None = None,
                 duration: float | None = None) -> dict:
    """Runs the job ("free" or "contact", module docstring); returns its real-time factors
    (wall and process CPU), per-tick costs and metrics. Raises ImportError without mujoco."""
    import mujoco

    cfg = cfg or MujocoJobConfig()
    contact = experiment == "contact"
    if experiment not in ("free", "contact"):
        raise ValueError(f"experiment: {experiment!r}; one of 'free', 'contact'")
    probe = mujoco.MjModel.from_xml_string(MjcfFromUrdf(time_step=cfg.time_step))
    probe_data = mujoco.MjData(probe)
    probe_data.qpos[:] = Q0
    mujoco.mj_forward(probe, probe_data)
    x0 = probe_data.site("tip").xpos.copy()
    quat0 = probe_data.site("tip").xquat.copy()
    wall_x = x0[0] + TIP_RADIUS + cfg.gap if contact else None
    m = mujoco.MjModel.from_xml_string(MjcfFromUrdf(time_step=cfg.time_step, wall_x=wall_x))
    d = mujoco.MjData(m)
    d.qpos[:] = Q0
    mujoco.mj_forward(m, d)
    model = mujoco.MjModel.from_xml_string(MjcfFromUrdf(
        time_step=cfg.time_step, mass_scale=cfg.model_mass_scale, friction=False))
    cm = _ControllerModel(mujoco, model)
    tip_site = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, "tip")
    tau_max = np.array([m.actuator_ctrlrange[i, 1] for i in range(7)])
    f_c = cfg.friction_feedforward * np.array(PA10_COULOMB)
    sigma2 = cfg.friction_feedforward * np.array(PA10_VISCOUS)
    dt = 1.0 / cfg.inner_hz
    n_outer = int(round(cfg.inner_hz / cfg.outer_hz))
    n_sub = int(round(dt / cfg.time_step))
    if n_sub < 1 or abs(n_sub * cfg.time_step - dt) > 1e-12:
        raise ValueError(f"time_step {cfg.time_step} does not divide 1/inner_hz = {dt}")
    encoders = _Encoders(dt, cfg.encoder_resolution, cfg.velocity_cutoff_hz)
    K_FP, K_FI, K_FV = cfg.force_gains
    T_end = duration if duration is not None else (9.0 if contact else 3.3)
    steps = int(round(T_end / dt))
    integral = np.zeros(7)
    qdd_ref = np.zeros(7)
    v_k = np.zeros(7)
    t_k = 0.0
    F_int = 0.0
    n_above = 0
    force_mode = False
    t_contact = None
    selection = np.zeros((6, 6))
    F_d = 0.0
    log = np.zeros((steps, 6))
    tick_ns = np.zeros(steps, dtype=np.int64)
    physics_ns = np.zeros(steps, dtype=np.int64)
    clock = time.perf_counter_ns
    c0, w0 = time.process_time(), time.perf_counter()
    k = 0
    for k in range(steps):
        t = k * dt
        F_s = _ContactForceX(mujoco, m, d) if contact else 0.0  # from the last step
        p0 = clock()
        mujoco.mj_step1(m, d)
        p1 = clock()
        q, v = encoders.Read(d.qpos)
        x_d, v_d, a_d = x0.copy(), np.zeros(3), np.zeros(3)
        u_force, F_task, sel = None, None, None
        if not contact:
            s, s_dot, s_ddot = _Quintic(t - 0.3, 2.0)
            x_d[1] += 0.2 * s
            v_d[1], a_d[1] = 0.2 * s_dot, 0.2 * s_ddot
        else:
            if not force_mode:
                x_d[0] += cfg.approach_speed * max(0.0, t - 0.2)
                v_d[0] = cfg.approach_speed if t > 0.2 else 0.0
                n_above = n_above + 1 if (F_s > 0.3 and t > 0.2) else 0
                if n_above >= 3:
                    force_mode, t_contact = True, t
            if force_mode:
                tau_c = t - t_contact
                F_d = 1.0 if tau_c < 3.5 else 1.0 + 9.0 * min(1.0, (tau_c - 3.5) / 0.5)
                selection[0, 0] = 1.0
                sel = selection
                e_F = F_d - F_s
                if k % n_outer == 0:  # the force integral, with anti-windup off the wall
                    if F_s > 0.05:
                        F_int += e_F * dt * n_outer
                    else:
                        F_int *= math.exp(-dt * n_outer / 0.1)
                u_force = np.zeros(6)
                u_force[0] = K_FP * e_F + K_FI * F_int
                F_task = np.zeros(6)
                F_task[0] = F_d
        cm.Update(q, v)
        JtF = cm.J.T @ F_task if F_task is not None else np.zeros(7)
        if k % n_outer == 0:  # outer: OSC, then the model's acceleration (eq 20)
            if force_mode:
                u_force[0] -= K_FV * (cm.J[0] @ v)
            tau_osc, _ = _Osc(cm, cfg, v, x_d, v_d, a_d, quat0, q, sel, u_force, F_task)
            qdd_ref = cm.MassSolve(tau_osc - cm.d.qfrc_bias - JtF)
            v_k, t_k = v.copy(), t
        # inner: the velocity reference and its PI
        v_ref = v_k + qdd_ref * (t - t_k)
        e_v = v_ref - v
        integral += e_v * dt
        tau = (cm.MassTimes(qdd_ref + cfg.kp_inner * e_v + cfg.ki_inner * integral)
               + cm.d.qfrc_bias + JtF + f_c * np.tanh(v_ref / 0.01) + sigma2 * v_ref)
        np.clip(tau, -tau_max, tau_max, out=tau)
        d.ctrl[:] = tau
        p2 = clock()
        mujoco.mj_step2(m, d)
        if n_sub > 1:
            mujoco.mj_step(m, d, n_sub - 1)
        p3 = clock()
        tick_ns[k], physics_ns[k] = p2 - p1, (p1 - p0) + (p3 - p2)
        tip = d.site_xpos[tip_site]
        log[k] = (t, *(tip - x_d), F_s, F_d)
        if not np.all(np.isfinite(d.qpos)) or np.linalg.norm(tip - x_d) > 0.5:
            break
    wall, cpu = time.perf_counter() - w0, time.process_time() - c0
    n = k + 1
    log, tick_ns, physics_ns = log[:n], tick_ns[:n], physics_ns[:n]
    outer = np.arange(n) % n_outer == 0
    simulated = n * dt
    return {
        "experiment": experiment,
        "simulated_s": simulated,
        "wall_s": wall,
        "cpu_s": cpu,
        "rtf": simulated / wall,
        "cpu_rtf": simulated / cpu,
        "outer_tick_us": float(np.median(tick_ns[outer])) * 1e-3,
        "inner_tick_us": float(np.median(tick_ns[~outer])) * 1e-3 if (~outer).any() else None,
        "physics_us_per_step": float(physics_ns.sum()) * 1e-3 / (n * n_sub),
        "t_contact": t_contact,
        "completed": bool(n == steps),
        "metrics": _ContactMetrics(log, t_contact) if contact else _FreeMetrics(log),
        "config": asdict(cfg),
    }


def _FreeMetrics(log: np.ndarray) -> dict:
    t, e = log[:, 0], np.linalg.norm(log[:, 1:4], axis=1) * 1e3
    move = (t >= 0.3) & (t < 2.3)
    return {"rms_move_mm": float(np.sqrt(np.mean(e[move] ** 2))) if move.any() else None,
            "max_move_mm": float(e[move].max()) if move.any() else None,
            "final_mm": float(e[-50:].mean())}


def _ContactMetrics(log: np.ndarray, t_contact) -> dict:
    if t_contact is None:
        return {"contact": False}
    t, F, F_d = log[:, 0], log[:, 4], log[:, 5]
    out = {"contact": True}
    for name, (a, b) in {"1N": (t_contact + 1.5, t_contact + 3.5),
                         "10N": (t_contact + 6.0, t_contact + 8.0)}.items():
        w = (t >= a) & (t < b)
        if w.sum() < 10:
            out[name] = None
            continue
        err = F[w] - F_d[w]
        out[name] = {"mean_error_N": float(err.mean()), "std_N": float(err.std()),
                     "peak_to_peak_N": float(F[w].max() - F[w].min())}
    return out
