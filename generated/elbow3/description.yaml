# A 3-DOF spatial elbow arm (anthropomorphic: a waist about the vertical axis, a shoulder and an
# elbow about parallel horizontal axes), standard DH.  Not a particular product: the numbers are a
# plausible small arm of ~0.9 m reach.  The same robot as robots/elbow3.urdf (docs/spatial.md).
name: elbow3
title: A 3-DOF spatial elbow arm (standard DH)
kind: spatial
convention: standard
gravity: [0, 0, -9.81]
dh:
  - joint: revolute        # waist: about z0 (vertical); frame 1 at the shoulder, y1 = z0
    a: 0.0
    alpha: pi/2
    d: 0.4
    theta: 0.0
    mass: 4.0
    com: [0.0, -0.2, 0.0]  # the column, below the shoulder
    inertia: [[0.06, 0.0, 0.0], [0.0, 0.01, 0.0], [0.0, 0.0, 0.06]]
    friction: 0.2
  - joint: revolute        # shoulder: upper arm of 0.5 m along x2
    a: 0.5
    alpha: 0.0
    d: 0.0
    theta: 0.0
    mass: 3.0
    com: [-0.25, 0.0, 0.02]
    inertia: [[0.004, 0.001, 0.0], [0.001, 0.065, 0.0005], [0.0, 0.0005, 0.065]]
    friction: 0.15
  - joint: revolute        # elbow: forearm of 0.4 m along x3; frame 3 at the tip
    a: 0.4
    alpha: 0.0
    d: 0.0
    theta: 0.0
    mass: 2.0
    com: [-0.2, 0.0, 0.0]
    inertia: [[0.002, 0.0, 0.0003], [0.0, 0.028, 0.0], [0.0003, 0.0, 0.028]]
    friction: 0.1
