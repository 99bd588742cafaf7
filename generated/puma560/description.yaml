# The PUMA 560 in modified (Craig) DH, with the kinematic and inertial parameters of
#   B. Armstrong, O. Khatib, J. Burdick, "The explicit dynamic model and inertial parameters of the
#   PUMA 560 arm", IEEE ICRA 1986, pp. 510-518,
# as tabulated in P. Corke's Robotics Toolbox (mdl_puma560akb: each row alpha_{i-1}, a_{i-1}, d_i;
# centres of mass in link frame i; inertias about the centre of mass, principal, axes of frame i).
# Assumptions, stated because the source does not give them:
# - link 1: AKB give only its moment about the joint axis (Izz1 = 0.35 kg m^2) and no mass.  Link 1
#   turns about the fixed axis z0 through its frame's origin, so only Izz1 enters the dynamics (the
#   base parameters show it); a physical tensor needs all three, so m1 = 1 kg at the origin and
#   Ixx1 = Iyy1 = 0.2 kg m^2 (none of them changes H, C, G);
# - no motor armature inertia and no friction (AKB's friction is motor-side and nonlinear): d = 0;
# - gravity along -z0 (the base frame's z axis points up); the tip is frame 6's origin, the wrist
#   centre (no tool).
name: puma560
title: PUMA 560 (Armstrong, Khatib & Burdick 1986; modified DH)
kind: spatial
convention: modified
gravity: [0, 0, -9.81]
source: Armstrong, Khatib & Burdick, ICRA 1986; Corke, Robotics Toolbox mdl_puma560akb
dh:
  - {joint: revolute, alpha: 0.0, a: 0.0, d: 0.0, theta: 0.0, mass: 1.0, com: [0.0, 0.0, 0.0],
     inertia: [[0.2, 0, 0], [0, 0.2, 0], [0, 0, 0.35]]}
  - {joint: revolute, alpha: -pi/2, a: 0.0, d: 0.2435, theta: 0.0, mass: 17.4, com: [0.068, 0.006, -0.016],
     inertia: [[0.13, 0, 0], [0, 0.524, 0], [0, 0, 0.539]]}
  - {joint: revolute, alpha: 0.0, a: 0.4318, d: -0.0934, theta: 0.0, mass: 4.8, com: [0.0, -0.070, 0.014],
     inertia: [[0.066, 0, 0], [0, 0.0125, 0], [0, 0, 0.066]]}
  - {joint: revolute, alpha: pi/2, a: -0.0203, d: 0.4331, theta: 0.0, mass: 0.82, com: [0.0, 0.0, -0.019],
     inertia: [[1.8e-3, 0, 0], [0, 1.8e-3, 0], [0, 0, 1.3e-3]]}
  - {joint: revolute, alpha: -pi/2, a: 0.0, d: 0.0, theta: 0.0, mass: 0.34, com: [0.0, 0.0, 0.0],
     inertia: [[0.3e-3, 0, 0], [0, 0.3e-3, 0], [0, 0, 0.4e-3]]}
  - {joint: revolute, alpha: pi/2, a: 0.0, d: 0.0, theta: 0.0, mass: 0.09, com: [0.0, 0.0, 0.032],
     inertia: [[0.15e-3, 0, 0], [0, 0.15e-3, 0], [0, 0, 0.04e-3]]}
