# Operational-space adaptive control (paper V.B, eqs. 12-15, corrected signs) on the 3-DOF spatial
# elbow arm (robots/elbow3.yaml): the task coordinates are the tip position (x, y, z), as many as the
# joints, and the task Jacobian is the linear rows of the geometric J (derive/spatial/task.py).  The
# tip follows a vertical circle in front of the arm (waist, shoulder and elbow all move), with no
# prior knowledge of theta (30 standard parameters), and grasps an unknown 1 kg payload halfway.
# Every number below is ours.
name: opspace_elbow3
description: Task-space adaptive tracking of a vertical circle by the spatial elbow arm, payload at 30 s
robot: elbow3
plant:
  type: arm
  q0: [0.24498, 0.77962, -1.63333]   # inverse kinematics of x_d(0) = (0.6, 0.15, 0.45) m, elbow down (ours)
  params: {d1: 0.0, d2: 0.0, d3: 0.0}   # no joint friction: theta of the law has none (the certificate's D = 0)
reference:
  type: circle
  center: [0.6, 0.0, 0.45]     # [m] in front of the waist, 0.05 m above the shoulder
  radius: 0.15                 # [m]
  period: 4.0                  # [s] per turn (0.24 m/s along the path)
  plane: yz                    # vertical, across the arm: counter-clockwise about +x
controller:
  type: opspace
  K_D: 100.0                   # task-space damping 100 I [N s/m] (ours)
  lam: 10.0                    # lambda = 10 I [1/s] (ours)
  Gamma: 50.0                  # Gamma = 50 I, 30x30 (ours)
  theta_hat0: zeros
  singularity:
    w0: 0.2                    # w = |det J| / det_scale (det_scale 0.139 m^3); the path keeps w >= 0.8
    mu_max: 0.03
events:
  - {type: payload, time: 30.0, mass: 1.0}   # 1 kg point mass at the tip
simulation:
  t_final: 60.0
  dt: 0.001
expect:
  max_abs_task_e_after: [55.0, 1.0e-4]  # [m] re-converged after the grasp (measured 1.8e-5 m)
