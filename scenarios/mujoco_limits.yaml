# What the controller does not know (docs/mujoco.md): a joint limit.  scenarios/mujoco/rr_limits.xml
# limits the elbow to q2 in [-0.3, 0.3] rad (MuJoCo's limit constraint); eq. 23 asks q2 to swing
# to +-0.5 rad.  Computed torque, which believes a free elbow, tracks joint 1 and pushes joint 2
# into its stop: the elbow's error is the 0.2 rad the stop takes off each swing.
name: mujoco_limits
description: Computed torque on MuJoCo's RR arm with the elbow limited to +-0.3 rad, 1 kHz
plant:
  type: mujoco
  model: mujoco/rr_limits.xml
reference:
  type: sinusoid          # q_d2 = -0.5 sin(0.5 pi t): beyond the stop
controller:
  type: computed_torque
  K_P: 100.0
  K_D: 20.0
simulation:
  t_final: 10.0
  dt: 0.001
  control:
    rate: 1000.0
expect:
  max_abs_e_after: [2.0, 0.25]    # [rad] measured 0.199 (q2 held at 0.3046 rad: the constraint is soft)
