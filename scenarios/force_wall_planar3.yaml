# Adaptive force control (paper V.C) of the 3-link planar arm on a wall: force along x, the tip held
# at y_d along the wall and the last link at phi_d (the task coordinates x, y, phi of planar3).
name: force_wall_planar3
description: 3-link arm pushing on a wall with its orientation held, adaptive force control, f_d step and ramp
robot: planar3
plant:
  type: arm_wall
  wall_x: 1.6                  # [m] (ours)
  k_e: 5000.0                  # [N/m] wall stiffness (ours)
  q0: [-0.5899, 1.8310, -1.0412]   # inverse kinematics of (1.58, 0.3) m, phi = 0.2 rad: 2 cm before the wall
reference:
  type: force_profile
  initial: 0.0                 # [N] touch the wall without pushing
  y_d: 0.3                     # [m] tip height held along the wall
  segments:
    - {type: step, time: 2.0, value: 10.0}              # 0 -> 10 N step
    - {type: ramp, start: 8.0, end: 12.0, value: 30.0}  # 10 -> 30 N ramp
controller:
  type: force
  k_e: 5000.0                  # known stiffness
  wall_x: 1.6                  # known wall position
  phi_d: 0.2                   # [rad] the last link's angle held
  K_D: 100.0                   # (ours)
  lam: 10.0                    # [1/s] (ours)
  Gamma: 300.0                 # 9x9 (ours)
  theta_hat0: zeros
simulation:
  t_final: 20.0
  dt: 0.001
expect:
  max_abs_force_e_after: [18.0, 1.0e-3]  # [N]
  max_abs_task_e_after: [18.0, 1.0e-6]   # [m, rad]
