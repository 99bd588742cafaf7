# Operational-space adaptive control (paper V.B, eqs. 12-15) on the 3-link planar arm: the task
# coordinates are the tip position AND the last link's angle (x, y, phi), as many as the joints, so
# the task Jacobian is square; det J = L1 L2 sin q2 (derive/task.py).  The tip follows a circle with
# the last link held horizontal; a payload is grasped at 30 s.  Gains as scenarios/opspace.yaml.
name: opspace_planar3
description: Task-space adaptive tracking of a circle with the orientation held, 3-link arm, payload at 30 s
robot: planar3
plant:
  type: arm                    # planar3's uniform rods: 1.0, 0.8, 0.5 m; 10, 5, 2.5 kg
  q0: [-0.4001, 1.8090, -1.4089]   # inverse kinematics of x_d(0) = (1.55, 0.4) m, phi = 0, sin q2 > 0 (ours)
reference:
  type: circle
  center: [1.3, 0.4]           # [m]; the wrist (tip - 0.5 m along phi_d) stays in [0.64, 1.14] m from the base
  radius: 0.25                 # [m]
  period: 4.0                  # [s] per turn, counter-clockwise
controller:
  type: opspace
  K_D: 200.0                   # task-space damping 200 I (N s/m on x, y; N m s/rad on phi) (ours)
  lam: 10.0                    # [1/s] (ours)
  Gamma: 300.0                 # 9x9 (ours)
  theta_hat0: zeros            # standard theta of planar3: 9 entries, 6 base parameters
  phi_d: 0.0                   # [rad] the last link held horizontal
  elbow: 1
events:
  - {type: payload, time: 30.0, mass: 2.0}   # 2 kg point mass at the tip of the last link
simulation:
  t_final: 60.0
  dt: 0.001
expect:
  max_abs_task_e_after: [55.0, 1.0e-3]  # [m, rad] re-converged after the grasp
