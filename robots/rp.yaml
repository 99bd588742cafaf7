# A revolute-prismatic arm: a 1 m link turning about the base, and a 0.5 m link sliding along it
# (q2 is the extension beyond the first link's tip, in metres).
name: rp
title: A revolute-prismatic (telescoping) arm
theta: standard
gravity: 9.81
links:
  - {joint: revolute, length: 1.0, mass: 10.0}
  - {joint: prismatic, length: 0.5, mass: 2.5, friction: 0.0}
