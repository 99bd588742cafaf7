# planar3 (robots/planar3.yaml) driven through gears: per joint a rotor of inertia Im behind a gear
# of ratio gear (reflected onto H's diagonal as Im gear^2: 0.75, 0.32, 0.09 kg m^2), Coulomb
# friction Fc tanh(qd / eps) (eps the default 0.01 rad/s) and a constant offset torque
# (docs/robots.md, "Joint terms").
name: planar3_geared
title: A 3-link planar arm with geared joints, Coulomb friction and offsets
theta: standard
gravity: 9.81
links:
  - {joint: revolute, length: 1.0, mass: 10.0, friction: 0.5}
  - {joint: revolute, length: 0.8, mass: 5.0, friction: 0.3}
  - {joint: revolute, length: 0.5, mass: 2.5, friction: 0.1}
joints:
  - {armature: 3.0e-4, gear_ratio: 50, coulomb: 2.0, offset: 0.3}
  - {armature: 2.0e-4, gear_ratio: 40, coulomb: 1.0, offset: -0.2}
  - {armature: 1.0e-4, gear_ratio: 30, coulomb: 0.5, offset: 0.1}
