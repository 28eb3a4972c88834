# The paper's own controllers as written (Vuong & Ang, Sections II–III), beside the tuned
# ones of fragments/tuned_gains.yaml. Each line says which equation or sentence of the paper
# it expresses; a value the paper does not give is the tuned block's (or the controller's
# default), named as such. Scenario files inherit `fragments/paper_designs.yaml#_<block>`.
#
# The conventional OSC (Section II.A, "a straight forward implementation", eqs 8–16). The
# paper tuned its motion gains "to reach the performance limits" (III.B) and gives no values:
# the gains, force gains, filters and period are the tuned conventional's. What the paper
# does write is eq 16's friction term: the whole viscous + Coulomb estimate τ̂_friction
# evaluated at the measured joint velocity ṽ (the conventional scheme has no reference joint
# velocity, Section I). No link-side estimate: the paper's OSC runs on the encoder angles.
_conventional:
  inherit: [tuned_gains.yaml#_conventional]
  controller: !Osc
    friction_compensation: true  # eq (16): τ = Jᵀ F + (I − Jᵀ J̄ᵀ) τ_null + τ̂_friction
    friction_velocity: measured  # τ̂_friction(ṽ): eq 16 at the differenced encoder velocity
    friction_compensation_scale: 1.0  # the whole estimate (the tuned OSC applies 64 %)
    deflection_compensation: false  # q = the encoders' θ̃ (the tuned OSC servos q̂)
# The multi-rate OSC (Section II.B, eqs 18–21; III.B): K_mp = 4000, K_md = 120 "for all
# experiments", eq 21 by "a simple Euler method" from the current measured state (the held
# end value q̇ + q̈ Δt: reference_mode hold), the inner computed-torque velocity PI of eqs
# 18–19 with Â scaling K_P, K_I (collocated_kd/ki null) and the whole friction estimate
# (eq 18 τ̂_Fric at the inner loop's reference velocity, the paper's motivation in Section I),
# the integral carried across outer periods, and Jᵀ F_sensor of the wrist sensor at the
# inner rate in eq 18 (`improved_force_path: false`: no inner split along the force axes,
# no reset at contact, no extra sensor low-pass). Not given by the paper: Δt, δt, the inner
# K_P, K_I (the controller's defaults, tuned on the rigid truth in the first round), the
# force gains (the tuned multi-rate's, as for the conventional), the null-space gains.
_multirate:
  controller: !MultirateOsc
    outer_period: 0.002
    inner_period: 0.0005
    gains:
      kp_motion: [4000.0, 4000.0, 4000.0, 4000.0, 4000.0, 4000.0]  # K_mp (III.B)
      kd_motion: [120.0, 120.0, 120.0, 120.0, 120.0, 120.0]  # K_md (III.B)
      kp_force: [0.19936590463703568, 0.19936590463703568, 0.19936590463703568,
                 0.19936590463703568, 0.19936590463703568, 0.19936590463703568]
      ki_force: [3.9873180927407135, 3.9873180927407135, 3.9873180927407135,
                 3.9873180927407135, 3.9873180927407135, 3.9873180927407135]
      kv_force: [283.25545616100703, 283.25545616100703, 283.25545616100703,
                 283.25545616100703, 283.25545616100703, 283.25545616100703]
    reference_mode: hold  # eq 21, explicit Euler from {q̇(t), q(t)}, held over Δt
    integral_policy: carry
    collocated_kd: null  # eqs 18–19: τ = Â (q̈_d + K_P e + K_I ∫e) + Ĉ + Ĝ + τ̂_Fric + Jᵀ F_s
    collocated_ki: null
    feedforward_cutoff_hz: 0.0
    friction_velocity: reference
    friction_compensation_scale: 1.0
    improved_force_path: false
    deflection_compensation: false
# The conventional OSC at 8 kHz (ref [15] of the paper; "even if the sampling rate is
# increased to 8KHz", III.D): controller, plant step, motor encoders and wrist sensor at
# 1.25e-4 s. The encoders' velocity filter (150 Hz), the JR3's 125 Hz filter, the amplifier
# and every other part of the truth stay as they are.
_8kHz:
  controller: !Osc
    period: 0.000125
  robot:
    plant: {time_step: 0.000125}
    encoders: {period: 0.000125}
    ft_sensor: {period: 0.000125}
