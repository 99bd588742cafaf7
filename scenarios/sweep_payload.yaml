# Robustness of paper VII.C's three controllers to an unknown payload and to parameter errors:
# PID (Table II) vs MRAC vs hybrid PID + MRAC on the pulse commands of compare.yaml, the arm
# grasping a point mass of 0-5 kg at the tip at 30 s, its links' masses, centres of mass and
# inertias off by up to +-10 % from the nominal arm the adaptive laws start from, and a small
# error in the initial joint angles.  200 draws x 3 controllers = 600 runs of 120 s (the
# horizon compare.yaml's regression bounds check).  rrarm-sweep scenarios/sweep_payload.yaml
name: sweep_payload
description: PID vs MRAC vs hybrid over payloads of 0-5 kg and +-10 % link parameter errors
base: compare.yaml
overrides:
  simulation.t_final: 120.0
  # r1 switches at 0, 50, 100 s and r2 at 10, 60, 110 s: the grasp at 30 s is followed by four switches.
  events: [{type: payload, time: 30.0, mass: 1.0}]
controllers: [pid, mrac, hybrid]
monte_carlo:
  seed: 20261215
  draws: 200
  vary:
    events[0].mass: {uniform: [0.01, 5.0]}     # a payload mass must be positive: 10 g stands for none
    plant.params.m1: {within_pct: 10}
    plant.params.m2: {within_pct: 10}
    plant.params.lc1: {within_pct: 10}
    plant.params.lc2: {within_pct: 10}
    plant.params.I1: {within_pct: 10}
    plant.params.I2: {within_pct: 10}
    plant.q0: {normal: [0.0, 0.02], size: 2}    # rad; the reference starts at rest at 0
metrics:
  - segments[1].max_abs_e_settled    # max |e| after the grasp, from 12 s after it on (rad)
  - max_abs_e_settled                # the same over the whole run, from 12 s on
  - joints[0].iae
  - joints[1].iae
  - joints[0].max_abs_tau
  - joints[1].max_abs_tau
binned:                              # per payload bin: medians, and paired counts on the same draw
  input: events[0].mass
  edges: [0.0, 1.0, 2.0, 3.0, 4.0, 5.0]
