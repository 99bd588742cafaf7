# What the controller does not know (docs/mujoco.md): motor armature.  scenarios/mujoco/rr_armature.xml
# is the paper's arm with a reflected rotor inertia of 0.5 kg m^2 on each joint (MuJoCo's
# `armature`, added to the mass matrix's diagonal), integrated by MuJoCo's semi-implicit Euler.
# Computed torque believes the arm without it; Slotine-Li adapts theta (I1 absorbs joint 1's
# armature exactly; joint 2's is not of the regressor's form, so a residual remains).
name: mujoco_armature
description: Computed torque vs Slotine-Li on MuJoCo's RR arm with 0.5 kg m^2 armature, 1 kHz
plant:
  type: mujoco
  model: mujoco/rr_armature.xml
reference:
  type: sinusoid
compare:
  computed_torque:
    type: computed_torque
    K_P: 100.0
    K_D: 20.0
  adaptive:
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
  horizon: 40.0
  controllers:
    computed_torque:
      max_abs_e_after: [20.0, 0.08]     # [rad] measured 0.053 (9.5e-5 on rrarm's plant, no armature)
    adaptive:
      max_abs_e_after: [30.0, 0.02]     # [rad] measured 0.0104 (0.0104 on rrarm's plant)
