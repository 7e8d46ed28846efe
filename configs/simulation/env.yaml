timestep_s: 0.002
integrator: RK4
sources:
  timestep_s: "modelling choice for the environment: 500 Hz, above the 283 Hz the ISO 2631-1 weightings and the 454 Hz ISO 2631-5 needs (docs/iso2631.md); 2 ms RK4 misses the truck-only seat r.m.s. by at most 4.6 % (bench/integrator_accuracy.py)"
  integrator: "modelling choice: 4th-order Runge-Kutta (docs/truck_model.md, integrator)"
