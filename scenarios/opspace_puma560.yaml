# Operational-space adaptive control of the tip POSE on the 6-DOF PUMA 560 (robots/puma560.yaml):
# the task is the wrist centre's position and the tip frame's orientation, the task Jacobian the
# 6 x 6 geometric J; the orientation error is the vector part of the error quaternion of R R_d^T
# (rrarm.control.pose: qrdd is the exact derivative of qrd, so the joint-space Lyapunov argument
# holds).  The wrist centre follows a vertical circle with the orientation held, no prior knowledge
# of theta (60 standard parameters), and grasps an unknown 1 kg payload at 20 s.  Every number is
# ours; the configuration was chosen so that w = |det J| / det_scale stays >= 0.9 along the path.
name: opspace_puma560
description: Task-space adaptive tracking of the tip pose (circle, orientation held) on the PUMA 560, payload at 20 s
robot: puma560
plant:
  type: arm
  q0: [-1.49865, 0.799, 0.40201, 1.29972, 1.29852, -0.20066]   # inverse kinematics of x_d(0), R_d (ours)
reference:
  type: circle
  center: [0.1, -0.685, -0.134]   # [m] base frame
  radius: 0.1                     # [m]
  period: 4.0                     # [s] per turn
  plane: xz                       # vertical: from +x towards +z
controller:
  type: opspace
  orientation_d: [0.996, 1.4251, 0.4837]   # [rad] rotation vector of R_d, held (the tip's at q0)
  # Task-space damping: N s/m on the position rows, N m s/rad on the orientation rows.  The wrist is very
  # light (H_66 ~ 4e-5 kg m^2, no motor armature): K_D_o / H_66 ~ 1250 1/s stays inside the RK4 step.
  K_D: [200.0, 200.0, 200.0, 0.05, 0.05, 0.05]
  lam: 10.0                       # lambda = 10 I [1/s] on e_p and e_o
  # Gamma (60x60, diagonal) per link: links 1-3, 4-5, 6 (as scenarios/puma560_adaptive.yaml, x 10)
  Gamma: [10.0, 10.0, 10.0, 10.0, 10.0, 10.0, 10.0, 10.0, 10.0, 10.0,
          10.0, 10.0, 10.0, 10.0, 10.0, 10.0, 10.0, 10.0, 10.0, 10.0,
          10.0, 10.0, 10.0, 10.0, 10.0, 10.0, 10.0, 10.0, 10.0, 10.0,
          0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1,
          0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1,
          0.01, 0.01, 0.01, 0.01, 0.01, 0.01, 0.01, 0.01, 0.01, 0.01]
  theta_hat0: zeros
events:
  - {type: payload, time: 20.0, mass: 1.0}   # 1 kg point mass at the wrist centre
simulation:
  t_final: 40.0
  dt: 0.001
expect:
  # [m on x, y, z; quaternion vector part on the orientation] measured 2.6e-4 m and 1.3e-3 on 35-40 s
  max_abs_task_e_after: [35.0, 5.0e-3]
