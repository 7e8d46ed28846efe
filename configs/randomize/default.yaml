# Domain randomisation of GentleDump: the range of each condition drawn per episode
# (uniform; ground uniform over its choices). Each range is the parameter's documented
# uncertainty where one exists; where none does, the source says so and gives the
# modelling range chosen. `gym.make("hislo/GentleDump-v2", randomize="default")`.
particle_density_kg_per_m3: {low: 2000.0, high: 2100.0}
bulk_density_kg_per_m3: {low: 1600.0, high: 1800.0}
median_diameter_m: {low: 0.75, high: 1.05}
geometric_std: {low: 1.25, high: 1.6}
initial_payload_kg: {low: 0.0, high: 50000.0}
ground: {choices: [frozen, medium, soft]}
suspension_stiffness_scale: {low: 0.85, high: 1.15}
suspension_damping_scale: {low: 0.75, high: 1.25}
tire_stiffness_scale: {low: 0.85, high: 1.15}
seat_stiffness_n_per_m: {low: 4046.0, high: 11240.0}
seat_damping_ns_per_m: {low: 500.0, high: 2000.0}
sources:
  particle_density_kg_per_m3: "hislo-facts.md section 4: bank density 2.0-2.1 t/m^3 (configs/material/frozen_oil_sand.yaml, 2,050)"
  bulk_density_kg_per_m3: "hislo-facts.md section 4: loose density 1.6-1.8 t/m^3 (configs/material/frozen_oil_sand.yaml, 1,700)"
  median_diameter_m: "no documented uncertainty (hislo-facts.md section 4 gives only 'lumps of 0.5-1.5 m are common'; the 0.9 m median is centred in that range): modelling range +-17 %, keeping the median well inside the 0.5-1.5 m clip range"
  geometric_std: "no documented uncertainty (the 1.4 of configs/material/frozen_oil_sand.yaml is an estimate, 'most of the mass between 0.5 and 1.5 m'): modelling range 1.25-1.6, from a narrow to a wide spread within that clip range"
  initial_payload_kg: "no documented distribution: modelling range from an empty body to half a pass left in it (carry-back of frozen material, or a part pass from the previous shovel); the load limit (initial payload plus every pass at most 120 % of the rated 218 t, Caterpillar's 10/10/20 payload policy) is checked separately"
  ground: "the three ground configs of the project (configs/ground/): frozen winter floor (Diss. section 1.6.1), medium-hard thawing floor (Diss. Appendix B), soft summer floor (Diss. sections 6.2, 7.2)"
  suspension_stiffness_scale: "no documented uncertainty (Diss. Table 6.5: K = M g / effective stroke, Diss. section 6.1.2): modelling range +-15 % on both struts together, for the gas charge and temperature of hydro-pneumatic struts; the struts are re-charged (preloaded) to the design ride height"
  suspension_damping_scale: "no documented uncertainty (Diss. eq. 6.2 assumes a damping ratio of 0.4): modelling range +-25 %, damping ratios 0.3-0.5"
  tire_stiffness_scale: "no documented uncertainty (configs/truck/cat793d.yaml: 630 kN over a 0.15 m rated deflection, in line with the ~4 MN/m of hislo-facts.md section 2): modelling range +-15 % (inflation pressure), lateral and longitudinal stiffnesses scaled with the vertical one whose shares they are"
  seat_stiffness_n_per_m: "the calibration's documented range (configs/truck/cat793d.yaml seat.stiffness_n_per_m; hislo-facts.md section 6: heavy-vehicle suspension seats resonate at 1.2-2 Hz, 4.0-11.2 kN/m for the 71.2 kg the seat suspension carries)"
  seat_damping_ns_per_m: "the calibration's documented range (configs/truck/cat793d.yaml seat.damping_ns_per_m; hislo-facts.md section 6: heavy-vehicle suspension seats 0.5-2 kNs/m)"
