# What the controller does not know (docs/mujoco.md): Coulomb friction.  scenarios/mujoco/rr_friction.xml
# is the paper's arm with MuJoCo's `frictionloss` of 2 N m on each joint (dry friction, solved as a
# constraint).  PD with gravity compensation (as scenarios/pd.yaml) stops wherever the position
# error's torque K_P |e| falls below the friction: |e| up to 2 / K_P = 0.02 rad on each joint
# (on rrarm's plant, without friction, the error goes to zero).
name: mujoco_friction
description: PD set-point regulation on MuJoCo's RR arm with 2 N m Coulomb friction, 1 kHz
plant:
  type: mujoco
  model: mujoco/rr_friction.xml
reference:
  type: setpoint
  q_d: [0.5, -0.3]
controller:
  type: pd
  K_P: 100.0
  K_D: 20.0
  gravity_compensation: true
simulation:
  t_final: 20.0
  dt: 0.001
  control:
    rate: 1000.0
expect:
  max_abs_e_after: [10.0, 0.01]   # [rad] measured 0.004 (stuck within 2 / K_P; 7.8e-7 on rrarm's plant)
