# Computed torque (paper VI.B) on the revolute-prismatic arm rp (robots/rp.yaml): joint 1 turns
# (rad), joint 2 slides along link 1's direction (m).  Gains K_P = 2000, K_D = 1000 as in the
# paper, exact model.  The prismatic joint's reference is in metres: q2 is link 2's extension
# beyond link 1's tip (robots/rp.yaml), and oscillates about 0 by +-0.1 m.
name: rp_computed_torque
description: Computed-torque tracking on the RP arm (prismatic reference in metres)
robot: rp
plant:
  type: arm
reference:
  type: sinusoid
  amplitude: [0.4, 0.1]                          # [rad], [m]
  omega: [1.2566370614359172, 1.5707963267948966]  # 0.4 pi, 0.5 pi [rad/s]
controller:
  type: computed_torque
  K_P: 2000.0
  K_D: 1000.0
simulation:
  t_final: 10.0
  dt: 0.001
expect:
  max_abs_e_after: [5.0, 1.0e-5]    # measured 2.2e-8
