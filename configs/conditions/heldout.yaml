# Held-out condition sets for robustness evaluation (bench/robustness_conditions.py):
# the configured env and three named corner cases, each with at least one condition
# outside the training ranges of configs/randomize/default.yaml. A condition left out
# keeps the configured value.
sets:
  nominal:
    initial_payload_kg: 0.0
  soft_dense_50t:
    ground: soft
    particle_density_kg_per_m3: 2460.0
    bulk_density_kg_per_m3: 2040.0
    initial_payload_kg: 50000.0
  medium_coarse_soft_truck:
    ground: medium
    median_diameter_m: 1.1
    geometric_std: 1.6
    suspension_stiffness_scale: 0.85
    tire_stiffness_scale: 0.85
    seat_stiffness_n_per_m: 4046.0
  frozen_fine_stiff_truck:
    particle_density_kg_per_m3: 2000.0
    bulk_density_kg_per_m3: 1600.0
    median_diameter_m: 0.7
    geometric_std: 1.25
    suspension_stiffness_scale: 1.15
    suspension_damping_scale: 0.75
    seat_stiffness_n_per_m: 11240.0
    seat_damping_ns_per_m: 500.0
sources:
  sets.nominal: "the env as configured (configs/env/gentle_dump.yaml), the reference of the others"
  sets.soft_dense_50t: "corner case: soft summer ground (Diss. section 6.2), material 20 % denser than the configured 2,050 / 1,700 kg/m^3 (outside the documented 2.0-2.1 and 1.6-1.8 t/m^3 of hislo-facts.md section 4), 50 t already in the body"
  sets.medium_coarse_soft_truck: "corner case: thawing ground (Diss. Appendix B), coarser lumps (median 1.1 m, beyond the training range, at its widest spread 1.6), struts and tires at the low end of their training ranges (-15 %), the softest seat of the calibration range"
  sets.frozen_fine_stiff_truck: "corner case: frozen ground, the lightest documented material (2.0 / 1.6 t/m^3), finer lumps (median 0.7 m, below the training range), stiff struts (+15 %) with light damping (-25 %), the stiffest and least damped seat of the calibration ranges"
