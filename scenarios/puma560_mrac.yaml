# Model-reference adaptive control (paper VI.C) on the 6-DOF PUMA 560 (robots/puma560.yaml): one
# reference model W_m = 1/(s^2 + 8 s + 25) (eq. 24) per joint turns six pulse trains into q_d,
# qd_d, qdd_d, tracked by the adaptive law of eqs. 6-7 over the standard theta (60 entries, 36 base).
# The trains are ours (r = 12.5 commands 0.5 rad through W_m's DC gain 1/25), staggered so that the
# joints do not all move at once; the gains are those of scenarios/puma560_adaptive.yaml (per joint,
# scaled to the very light wrist of a model without motor armature).  At 17.5 s the arm grasps a
# 2 kg point mass at the wrist centre, as in scenarios/puma560_adaptive.yaml: every joint has been
# back at its low level since 15 s (W_m, poles -4 +- 3j, settles in ~1 s), so the grasp happens
# at rest, and the second round of pulses (20-35 s) moves the load while theta_hat re-adapts.
name: puma560_mrac
description: MRAC of the PUMA 560 driven by one pulse train per joint, 2 kg payload grasped at 17.5 s
robot: puma560
plant:
  type: arm
reference:
  type: pulses
  r1: {low: 0.0, high: 12.5, period: 20.0, width: 10.0, delay: 0.0}
  r2: {low: 0.0, high: -10.0, period: 20.0, width: 10.0, delay: 1.0}
  r3: {low: 0.0, high: 10.0, period: 20.0, width: 10.0, delay: 2.0}
  r4: {low: 0.0, high: 12.5, period: 20.0, width: 10.0, delay: 3.0}
  r5: {low: 0.0, high: -12.5, period: 20.0, width: 10.0, delay: 4.0}
  r6: {low: 0.0, high: 12.5, period: 20.0, width: 10.0, delay: 5.0}
controller:
  type: mrac
  reference_model: {a_m1: 8.0, a_m0: 25.0, b_m: 1.0}     # eq. 24, per joint
  adaptive:
    K_D: [20.0, 20.0, 4.0, 0.05, 0.02, 0.004]
    lam: 5.0
    Gamma: [1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0,
            1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0,
            1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0,
            0.01, 0.01, 0.01, 0.01, 0.01, 0.01, 0.01, 0.01, 0.01, 0.01,
            0.01, 0.01, 0.01, 0.01, 0.01, 0.01, 0.01, 0.01, 0.01, 0.01,
            0.001, 0.001, 0.001, 0.001, 0.001, 0.001, 0.001, 0.001, 0.001, 0.001]
    theta_hat0: zeros
events:
  - {type: payload, time: 17.5, mass: 2.0}
simulation:
  t_final: 40.0
  dt: 0.001
expect:
  # [rad] measured 0.028 on 30-40 s (joint 5; 0.012 without the payload), 0.032 just after the
  # grasp (joint 2 sags, 17.8 s), 0.14 in the first pulses
  max_abs_e_after: [30.0, 0.06]
