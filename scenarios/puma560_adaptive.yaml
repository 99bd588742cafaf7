# Joint-space adaptive control (Slotine-Li, paper eqs. 6-7 with the corrected sign of s) on the
# 6-DOF PUMA 560 (robots/puma560.yaml: Armstrong, Khatib & Burdick 1986), standard theta: per link
# m, m c (3), the inertia about the link frame's origin (6): 60 entries, 36 base parameters.  At
# 20 s the arm grasps a 2 kg point mass at the wrist centre (the tip frame's origin); computed
# torque keeps its nominal model.  The sinusoids are ours: six distinct frequencies so that the
# reference keeps exciting the base parameters.
name: puma560_adaptive
description: Slotine-Li adaptive tracking on the PUMA 560, 2 kg payload grasped at 20 s, vs computed torque
robot: puma560
plant:
  type: arm
reference:
  type: sinusoid
  amplitude: [0.5, -0.4, 0.4, 0.6, -0.5, 0.6]        # [rad]
  omega: [1.2566370614359172, 1.5707963267948966, 2.199114857512855, 2.5132741228718345, 2.827433388230814, 3.141592653589793]   # 0.4 pi .. 1.0 pi [rad/s]
compare:
  adaptive:
    type: adaptive
    # Gains per joint, scaled to the joint's inertia (H_ii ~ 2.7, 1.7, 0.32, 1.7e-3, 6.4e-4, 4e-5 kg m^2:
    # the model has no motor armature, so the wrist is very light and K_D / H_ii bounds the RK4 step).
    K_D: [20.0, 20.0, 4.0, 0.05, 0.02, 0.004]
    lam: 5.0
    # Gamma (60x60, diagonal) per link: links 1-3, 4-5, 6 (Y Gamma Y^T / H_ii sets the adaptation's speed).
    Gamma: [1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0,
            1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0,
            1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0,
            0.01, 0.01, 0.01, 0.01, 0.01, 0.01, 0.01, 0.01, 0.01, 0.01,
            0.01, 0.01, 0.01, 0.01, 0.01, 0.01, 0.01, 0.01, 0.01, 0.01,
            0.001, 0.001, 0.001, 0.001, 0.001, 0.001, 0.001, 0.001, 0.001, 0.001]
    theta_hat0: zeros
  computed_torque:
    type: computed_torque   # believes the nominal arm throughout
    K_P: 400.0
    K_D: 40.0
events:
  - {type: payload, time: 20.0, mass: 2.0}
simulation:
  t_final: 40.0
  dt: 0.001
expect:
  controllers:
    adaptive:
      max_abs_e_after: [30.0, 0.15]       # [rad] measured 0.072 on 30-40 s (the light wrist adapts slowly)
    computed_torque:
      max_abs_e_after: [25.0, 0.35]       # [rad] measured 0.17 (joint 5) with the stale model
