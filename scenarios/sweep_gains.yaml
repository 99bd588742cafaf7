# The joint-space adaptive law (eqs. 6-7) of adaptive.yaml over a 2-D grid of its gains: the
# damping K_D (x I) against lambda of s = edot + lambda e, Gamma = 10 I as there.  Tracking of
# eq. 23 from rest with theta_hat(0) = 0, on 100 s (adaptive.yaml runs 400 s).  The heat map
# shows the first metric over the grid.  rrarm-sweep scenarios/sweep_gains.yaml
name: sweep_gains
description: Slotine-Li adaptive control over K_D x lambda (Gamma = 10 I)
base: adaptive.yaml
overrides:
  simulation.t_final: 100.0
grid:
  controller.K_D: [10.0, 20.0, 50.0, 100.0, 200.0]   # from K_D ~ 300 on, RK4 at dt = 1 ms is unstable
  controller.lam: {linspace: [1.0, 10.0, 4]}
metrics:
  - max_abs_e_settled                # max |e| from 10 s on (rad)
  - base_parameters.relative_error   # ||B theta_hat - B theta|| / ||B theta|| at 100 s
  - joints[0].max_abs_tau
  - joints[1].max_abs_tau
