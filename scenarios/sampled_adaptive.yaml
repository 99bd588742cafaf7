# The controller as a digital controller runs it (docs/sampled.md): Slotine-Li adaptive tracking of
# eq. 23 on the paper's arm at 1 kHz, reading encoders of 2^16 counts per revolution one period
# late, with seeded Gaussian noise on q and qd, its torque held over the period (zero-order hold)
# and limited to 120 / 40 N m.  theta_hat advances once per period (explicit Euler of the
# adaptation law, rrarm.sim.discrete).  rrarm-export exports exactly this step.
name: sampled_adaptive
description: Slotine-Li at 1 kHz, one period of delay, 16-bit encoders, sensor noise, saturated torque
plant:
  type: rr_arm
reference:
  type: sinusoid
controller:
  type: adaptive
  K_D: 20.0
  lam: 5.0
  Gamma: 10.0
  theta_hat0: zeros
simulation:
  t_final: 100.0
  dt: 0.001
  control:
    rate: 1000.0
    delay_samples: 1
    noise: {q: 1.0e-5, qd: 1.0e-3}
    quantization: 65536
    saturation: [120.0, 40.0]
    seed: 7
expect:
  horizon: 40.0
  max_abs_e_after: [30.0, 3.0e-3]  # [rad] measured 1.1e-3 (the continuous loop: 9.6e-4, still adapting)
