# The paper's RR arm (as robots/rr.yaml) with the standard inertial parameters as theta: per link
# mass, first moment m lc and inertia about the joint I + m lc^2, with L1, L2 and g known.
# 4 base parameters, where eq. 22's theta has 5.
name: rr_standard
title: The paper's planar RR arm, standard inertial parameters
theta: standard
gravity: 9.81
links:
  - {joint: revolute, length: 1.0, mass: 10.0}
  - {joint: revolute, length: 0.5, mass: 2.5}
