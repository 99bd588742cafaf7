# The paper's planar RR arm (paper VI.B): L1 = 1.0 m, L2 = 0.5 m, m1 = 10 kg, m2 = 2.5 kg.  The
# paper gives no centres of mass or inertias: uniform rods (lc = L/2, I = m L^2/12, the defaults).
name: rr
title: The paper's planar RR arm (VI.B)
theta: paper            # paper eq. 22: [m1 lc1^2, m2 L1^2, m2 lc2^2, m2 L1 lc2, I1, I2, m1 lc1 g, m2 L1 g, m2 lc2 g]
gravity: 9.81
links:
  - {joint: revolute, length: 1.0, mass: 10.0}
  - {joint: revolute, length: 0.5, mass: 2.5}
