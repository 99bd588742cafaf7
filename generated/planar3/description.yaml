# A 3-link planar arm in the vertical plane: uniform rods of 1.0, 0.8 and 0.5 m.
name: planar3
title: A 3-link planar arm
theta: standard
gravity: 9.81
links:
  - {joint: revolute, length: 1.0, mass: 10.0}
  - {joint: revolute, length: 0.8, mass: 5.0}
  - {joint: revolute, length: 0.5, mass: 2.5}
