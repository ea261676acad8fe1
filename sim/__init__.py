"""flatquat software-in-the-loop simulation (issue 4).

Modules
  params      plant profiles (paper Section 4.1, Crazyflie 2.1) with units and sources
  plant       the simulation model (29)-(30), (3), (10); motors, lag, noise, pushes; RK4 on the unit sphere
  trajectory  the paper's scenario, the figure-eight, Crazyflie degree-7 piecewise polynomials (33-column CSV)
  reference   the Python reference controller lambdified from symbolic/ (for comparison with the C core)
  core        the C controller core (firmware_shim/core) through the cffi bindings
  loop        the closed loops: `continuous` (controller in every RK4 stage) and `firmware` (1 kHz tick)
  run         one simulation from options (SimOptions -> Run, metrics)
  metrics     tracking figures of a run; feasibility report of a trajectory
  plots       the paper's Fig. 2/3/5 redrawn
  cloop       the firmware-mode loop in C (csrc/; built by build_cloop.py): benchmarks and Monte Carlo
  montecarlo  seeded Monte Carlo over mass, inertia, initial error and noise
  studies     the paper reproduced and the studies, written to docs/figures/results.md (`make figures`)
  cli         `flatquat simulate` and `flatquat montecarlo`
  bench       wall-time benchmarks for `make bench`

Nothing runs at import.
"""
