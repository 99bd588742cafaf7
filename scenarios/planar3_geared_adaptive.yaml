# Joint-space adaptive control (Slotine-Li, paper eqs. 6-7 with the corrected sign of s) on
# planar3_geared (robots/planar3_geared.yaml): planar3 behind gears, with Coulomb friction and
# offset torques.  With friction: true the law estimates theta_friction: the standard parameters
# of each link and the reflected armature Ia_i = Im_i gear_i^2 (12 entries, 8 base combinations:
# Ia1 is only identifiable with Izz1, docs/robots.md), then d_i, Fc_i and offset_i (9 more).
# Y's Coulomb columns are the plant's own smooth form tanh(qd_i / eps) at the measured qd, so
# Y theta = H qrdd + C qrd + G + D qrd + F(qd) holds exactly and the certificate
# adaptive_joint_space applies unchanged (docs/design.md §3, "Joint terms").
name: planar3_geared_adaptive
description: Slotine-Li adaptive tracking on planar3_geared, estimating armature, viscous and Coulomb friction and offsets
robot: planar3_geared
plant:
  type: arm
reference:
  type: sinusoid
  amplitude: [0.4, -0.5, 0.6]                   # [rad]
  omega: [1.2566370614359172, 1.5707963267948966, 2.199114857512855]   # 0.4 pi, 0.5 pi, 0.7 pi [rad/s]
controller:
  type: adaptive
  friction: true          # theta_friction: 12 + 9 entries
  K_D: 100.0
  lam: 5.0
  Gamma: 10.0             # 21x21
  theta_hat0: zeros
simulation:
  t_final: 200.0
  dt: 0.001
expect:
  horizon: 100.0
  max_abs_e_after: [80.0, 1.5e-3]    # measured 8.6e-4
  base_rel_error_below: 0.2        # measured 0.118 at 100 s (0.12 at 200 s: three sinusoids excite
                                   # the 17 base and friction directions unevenly)
