# rrarm's controller on MuJoCo's physics (docs/mujoco.md): Slotine-Li adaptive tracking of eq. 23
# (as scenarios/adaptive.yaml) at a 1 kHz control rate, the plant scenarios/mujoco/rr.xml -- the
# paper's arm as MuJoCo sees it, nothing rrarm's model lacks, MuJoCo's RK4 at dt -- stepped by
# MuJoCo, one compiled controller call per period.  The same run on rrarm's plant agrees to the
# integrators' round-off (tests/mujoco/test_mujoco_agrees.py).
name: mujoco_rr
description: Slotine-Li on the RR arm simulated by MuJoCo (exact model, RK4), 1 kHz
plant:
  type: mujoco
  model: mujoco/rr.xml
reference:
  type: sinusoid
controller:
  type: adaptive
  K_D: 100.0
  lam: 5.0
  Gamma: 10.0
  theta_hat0: zeros
simulation:
  t_final: 40.0
  dt: 0.001
  control:
    rate: 1000.0
expect:
  horizon: 10.0
  max_abs_e_after: [8.0, 0.05]      # [rad] measured 0.032 (theta_hat(0) = 0: still adapting at 10 s)
