# What the controller does not know (docs/mujoco.md): a payload.  scenarios/mujoco/rr_payload.xml
# carries a 1 kg point mass at the tip of link 2 from the start, a body of MuJoCo's model that the
# controllers' model of the arm does not have.  Computed torque keeps the nominal model;
# Slotine-Li adapts theta to the arm with its payload (a payload is of the regressor's form).
name: mujoco_payload
description: Computed torque vs Slotine-Li on MuJoCo's RR arm carrying a 1 kg payload, 1 kHz
plant:
  type: mujoco
  model: mujoco/rr_payload.xml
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
  controllers:
    computed_torque:
      max_abs_e_after: [20.0, 0.4]      # [rad] measured 0.291 (9.5e-5 on rrarm's plant, no payload)
    adaptive:
      max_abs_e_after: [30.0, 0.02]     # [rad] measured 0.0108 (0.0104 on rrarm's plant)
