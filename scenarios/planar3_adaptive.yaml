# Joint-space adaptive control (Slotine-Li, paper eqs. 6-7 with the corrected sign of s) on the
# 3-link planar arm planar3 (robots/planar3.yaml) with the standard theta: per link m_i,
# mx_i = m_i lc_i, Izz_i = I_i + m_i lc_i^2 (9 entries, 6 base parameters that carry the known
# lengths, docs/robots.md).  The paper's eq. 23 is for 2 joints: the sinusoid of each joint is
# stated here, three distinct frequencies so that the reference keeps exciting every base parameter.
name: planar3_adaptive
description: Slotine-Li adaptive tracking on planar3 (standard theta), theta_hat(0) = 0
robot: planar3
plant:
  type: arm
reference:
  type: sinusoid
  amplitude: [0.4, -0.5, 0.6]                   # [rad]
  omega: [1.2566370614359172, 1.5707963267948966, 2.199114857512855]   # 0.4 pi, 0.5 pi, 0.7 pi [rad/s]
controller:
  type: adaptive
  K_D: 100.0              # K_D = 100 I, as scenarios/adaptive.yaml
  lam: 5.0
  Gamma: 10.0             # 9x9
  theta_hat0: zeros
simulation:
  t_final: 200.0
  dt: 0.001
expect:
  horizon: 100.0
  max_abs_e_after: [80.0, 1.5e-3]    # measured 5.9e-4
  base_rel_error_below: 0.1        # measured 0.055 at 100 s
