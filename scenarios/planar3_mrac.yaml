# Model-reference adaptive control (paper VI.C, Figs. 3-6) on the 3-link planar arm planar3: one
# reference model W_m = 1/(s^2 + 8 s + 25) (eq. 24) per joint turns the pulse commands r1, r2, r3
# into q_d, qd_d, qdd_d, tracked by the adaptive law of eqs. 6-7 over planar3's standard theta.
# The paper's pulse trains are for 2 joints: one train per joint is stated here (r = 12.5 commands
# 0.5 rad through W_m's DC gain 1/25).
name: planar3_mrac
description: MRAC of planar3 driven by one pulse train per joint
robot: planar3
plant:
  type: arm
reference:
  type: pulses
  r1: {low: 0.0, high: 12.5, period: 100.0, width: 50.0, delay: 0.0}
  r2: {low: 0.0, high: -12.5, period: 100.0, width: 50.0, delay: 10.0}
  r3: {low: 0.0, high: 10.0, period: 100.0, width: 50.0, delay: 20.0}
controller:
  type: mrac
  reference_model: {a_m1: 8.0, a_m0: 25.0, b_m: 1.0}     # eq. 24, per joint
  adaptive:
    K_D: 100.0
    lam: 5.0
    Gamma: 10.0
    theta_hat0: zeros
simulation:
  t_final: 400.0
  dt: 0.001
expect:
  horizon: 120.0
  max_abs_e_after: [100.0, 5.0e-3]   # measured 1.1e-3
  base_rel_error_below: 0.1        # measured 0.047 at 120 s
