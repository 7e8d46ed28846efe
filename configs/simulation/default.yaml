timestep_s: 0.001
integrator: RK4
sources:
  timestep_s: "modelling choice: 1 kHz, a sampling rate for the ISO 2631 weightings with margin over the 80 Hz band edge"
  integrator: "modelling choice: 4th-order Runge-Kutta; implicitfast at 1 ms is 1st order in the damping and misses the seat-pan end-stop transients by about 14 % r.m.s. (bench/integrator_accuracy.py)"
