# What the controller does not know, on the PUMA 560 (docs/mujoco.md): scenarios/mujoco/puma560_payload.xml
# is robots/puma560.yaml with the three large motors' reflected rotor inertia as armature
# (Armstrong, Khatib & Burdick 1986: 1.14, 4.71, 0.83 kg m^2 on joints 1-3) and a 2 kg point mass
# at the wrist centre, neither of which the controllers' model has; MuJoCo's semi-implicit Euler
# at dt.  (With the wrist motors' 0.2, 0.18, 0.19 kg m^2 too the wrist is ~100 times heavier than
# the model's, and these wrist gains, scaled to the model's wrist, leave errors above 1 rad.)
# Computed torque keeps the nominal model; Slotine-Li (gains of scenarios/puma560_adaptive.yaml)
# adapts its 60 theta_hat.  500 Hz control.
name: mujoco_puma560
description: Computed torque vs Slotine-Li on MuJoCo's PUMA 560 with armature and a 2 kg payload, 500 Hz
robot: puma560
plant:
  type: mujoco
  model: mujoco/puma560_payload.xml
reference:
  type: sinusoid
  amplitude: [0.5, -0.4, 0.4, 0.6, -0.5, 0.6]        # [rad]
  omega: [1.2566370614359172, 1.5707963267948966, 2.199114857512855, 2.5132741228718345, 2.827433388230814, 3.141592653589793]
compare:
  adaptive:
    type: adaptive
    K_D: [20.0, 20.0, 4.0, 0.05, 0.02, 0.004]
    lam: 5.0
    Gamma: [1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0,
            1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0,
            1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0,
            0.01, 0.01, 0.01, 0.01, 0.01, 0.01, 0.01, 0.01, 0.01, 0.01,
            0.01, 0.01, 0.01, 0.01, 0.01, 0.01, 0.01, 0.01, 0.01, 0.01,
            0.001, 0.001, 0.001, 0.001, 0.001, 0.001, 0.001, 0.001, 0.001, 0.001]
    theta_hat0: zeros
  computed_torque:
    type: computed_torque
    K_P: 400.0
    K_D: 40.0
simulation:
  t_final: 20.0
  dt: 0.001
  control:
    rate: 500.0
expect:
  controllers:
    adaptive:
      max_abs_e_after: [15.0, 0.1]      # [rad] measured 0.060 (0.038 on rrarm's plant)
    computed_torque:
      max_abs_e_after: [10.0, 0.3]      # [rad] measured 0.216 (2.5e-4 on rrarm's plant)
