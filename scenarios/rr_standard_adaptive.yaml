# The paper's adaptive experiment (scenarios/adaptive.yaml: Slotine-Li, eqs. 6-7, eq. 23, same
# gains, theta_hat(0) = 0) on rr_standard: the same arm with the standard theta -- per link m_i,
# mx_i = m_i lc_i, Izz_i = I_i + m_i lc_i^2 with L1, L2 and g known -- so 6 estimates and 4 base
# parameters instead of eq. 22's 9 and 5 (docs/robots.md).  The README compares how fast the two
# parametrisations learn.
name: rr_standard_adaptive
description: Joint-space adaptive tracking of eq. 23 on rr_standard (standard theta), theta_hat(0) = 0
robot: rr_standard
plant:
  type: arm
reference:
  type: sinusoid          # eq. 23
controller:
  type: adaptive
  K_D: 100.0
  lam: 5.0
  Gamma: 10.0             # 6x6
  theta_hat0: zeros
simulation:
  t_final: 400.0
  dt: 0.001
expect:
  max_abs_e_after: [300.0, 2.0e-4]   # measured 1.01e-4
  base_rel_error_below: 0.15       # measured 0.097 at 400 s (eq. 22's theta: 2.1e-5)
