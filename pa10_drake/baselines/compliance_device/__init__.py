"""The paper's benchmark (§III.D, Figs 8–9): a 1-DOF pneumatic compliance module (PushCorp
AFD1100) carried by a position-controlled industrial arm (ABB IRB4400).

The arm moves the module along world x while the module regulates the contact force along
world y (20 N); an independent JR3 under the workpiece measures the force. Here:

* **carrier** — the IRB4400 flange, a massive body on a prismatic joint along world x driven
  by Drake's implicit PD-controlled actuator (stiff servo, computed inside SAP at every plant
  step, so a 1e6 N/m gain is stable at any step) with a feed-forward force; its set-point
  [x_d; ẋ_d] and feed-forward m_x ẍ_d are sampled at `carrier_period` (ZOH), as an
  industrial controller's interpolator would:

      u_x = clamp(K_p (x_d − x) + K_d (ẋ_d − ẋ) + m_x ẍ_d, ±u_max)
      x_d(t) = x₀ + D s(τ),  s = 10τ³ − 15τ⁴ + 6τ⁵,  τ = (t − t_c − t_delay)/T_move ∈ [0, 1]

  (t_c: contact time reported by the module, the arm program waits for it).
* **stage** — the module's moving carriage on a prismatic joint along world y on the
  carrier (stroke limits as joint limits), with the load cell welded at its front
  (`load_cell_weld`) and the probe (`tool`, spherical tip, frame `tool_tip`) beyond it.
  Seal friction: Coulomb through the implicit trick of drake_notes — a second actuator
  `stage_friction` with PdControllerGains(p = 0, d = d_f) and effort limit F_c (holds the
  stage still below F_c, slides at F_c above it) — plus viscous friction b as joint damping.
* **pneumatic actuator** (`PneumaticActuator`, discrete at `controller_period` T): a
  proportional pressure regulator + cylinder, a first-order lag of the net piston force with
  the supply limits, discretised exactly for a command held over the period:

      τ_p Ḟ_act = sat(F_cmd) − F_act,    sat = clamp(·, F_min, F_max)
      F_act,k+1 = sat(F_cmd,k) + (F_act,k − sat(F_cmd,k)) e^(−T/τ_p)

* **load cell** (`LoadCell`, at `load_cell.period`): the reaction of `load_cell_weld` turned
  into the force the probe exerts on its environment, f = R_WT f_pc + m_p g_W (probe weight
  compensated: the force part of the PA10 wrist sensor's law, `sensors.CompensatedToolWrench`;
  a load cell measures no moments), then the force entries of the `ForceSensorConfig` bias,
  seeded Gaussian noise, quantisation and first-order low-pass:

      y⁺ = α y + (1 − α) Q(F_true + b + w),  α = exp(−2π f_c T_lc)

* **force controller** (`DeviceForceController`, at T), n̂ = +y_W the device axis, f = n̂·F_meas:

      approach (mode 0):  F_cmd = k_v (v_app − ẏ) + I,   I⁺ = I + k_iv T (v_app − ẏ)
      contact when f ≥ F_thr at t_c:  F_sp(t) = F₀ + (F* − F₀) s((t − t_c)/T_ramp)
      force (mode 1):     F_cmd = c_ff F_sp + k_p e + I,  I⁺ = I + k_i T e,  e = F_sp − f

  saturated at [F_min, F_max] with conditional-integration anti-windup (I is frozen while
  the output is saturated and e pushes further into the limit); the switch is bumpless
  (I ← F_cmd − c_ff F₀). ẏ comes from the module's stroke sensor (ideal here).
* **truth** — the force the probe exerts on the wall, from the plant's contact results
  (`sensors.ContactWrench`): the "independent JR3 at the workpiece".

The wall is `robot.AddWall(plant, WallConfig(...))`, the same compliant point-contact wall
as the PA10's, turned by rpy = [0, 0, π/2] so that its frame's x (into the wall) is +y_W.
The probe tip has the PA10 probe's contact properties (models/pa10.urdf `tool_tip_collision`:
point stiffness 1e6 N/m, Hunt–Crossley dissipation 0, μ = 0.1).

Default parameters (sources and estimates):

* carrier (IRB4400 flange + module housing) 30 kg (*estimated*); the servo moves
  m_x = 30 + 1.5 + 0.2 = 31.7 kg.
* carrier servo K_p = 1e6 N/m, K_d = 1e4 N·s/m (*estimated*: ω_n = 178 rad/s = 28 Hz,
  ζ = 0.89 on m_x), set-point period 1 ms (*estimated*, IRC-class interpolator).
* stage (carriage + rod) 1.5 kg, probe beyond the load cell 0.2 kg (*estimated*).
* stroke 25 mm (AFD-class ~1 in; *estimated* for the AFD1100).
* seal friction F_c = 3 N (*estimated*, low-friction cylinder seals: 2–5 N), viscous
  b = 50 N·s/m (*estimated*); Coulomb regularisation d_f = 1e7 N·s/m (numerical: the stage
  creeps at F/d_f ≤ 0.3 µm/s below F_c — measured exactly F/d_f up to 1e7 at this mass and
  step; a soft d_f = 1e5 lets the stage creep 20 µm/s, a 1 N/s force drift on this wall).
* pressure time constant τ_p = 30 ms (*estimated*: proportional regulator + line + chamber
  volume, 20–50 ms for AFD-class devices).
* force range −110 … 110 N (*estimated*: a "0–110 N" push range; double-acting, as the
  PushCorp AFD92 manual describes opposed pairs of single-acting cylinders that push and
  pull to cancel the carriage weight in any orientation; set force_min = 0 for a
  single-acting module). Supply 80–90 psi dry air (PushCorp AFD92/AFD310 manuals).
* device controller period 1 ms (*estimated*); load cell: the `ForceSensorConfig` defaults
  (JR3-like, 2 kHz, bias −0.02 N in y), the same model as the PA10's wrist sensor.
* approach 5 mm/s over a 3 mm gap, contact at 1 N, ramp to 20 N in 0.5 s, settle 0.5 s,
  carrier move 0.2 m in 4 s starting 1.5 s after contact (the paper: 20 N, move along x).
* force PI k_p = 4, k_i = 160 1/s, c_ff = 1: `tuning/device_gains.TuneComplianceDevice`
  (see the config).

Limits of the model: the pressure dynamics are a linear lag of the force, without the
air-spring stiffness of the chambers or flow saturation; the stroke sensor is ideal; the
carrier is rigid across x (no arm compliance or path error in y) — so with a flat, aligned
wall the force disturbances come from seal friction, sensor noise and the wall's friction,
and a tilt of the wall (`wall.rpy`) is the way to load the module with a surface-following
task.

The package: `device_config.py` (the `!ComplianceDevice` config and geometry), `systems.py`
(the four small sampled systems, each with its law and ports), `device_diagram.py` (plant,
diagram, logs). It runs through `simulation.runner.Run` like any PA10 scenario (which judges
it: `runner.DeviceOutcome`) and reuses the project's time law, PI anti-windup and sensor
electronics; its force-PI grid search is `tuning/device_gains.py`.
"""


from pa10_drake.baselines.compliance_device.device_config import ComplianceDevice, InitialGap

__all__ = ["ComplianceDevice", "InitialGap"]
