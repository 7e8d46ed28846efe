# Domain randomisation of the material and the payload already in the truck only: what the
# fast tier can randomise (ground and truck parameters would need a new linearisation of its
# linear truck per episode), for training there (`hislo-train --randomize material`) and the
# same draws on the full env. Ranges and sources as configs/randomize/default.yaml.
particle_density_kg_per_m3: {low: 2000.0, high: 2100.0}
bulk_density_kg_per_m3: {low: 1600.0, high: 1800.0}
median_diameter_m: {low: 0.75, high: 1.05}
geometric_std: {low: 1.25, high: 1.6}
initial_payload_kg: {low: 0.0, high: 50000.0}
sources:
  particle_density_kg_per_m3: "hislo-facts.md section 4: bank density 2.0-2.1 t/m^3 (configs/material/frozen_oil_sand.yaml, 2,050)"
  bulk_density_kg_per_m3: "hislo-facts.md section 4: loose density 1.6-1.8 t/m^3 (configs/material/frozen_oil_sand.yaml, 1,700)"
  median_diameter_m: "no documented uncertainty (hislo-facts.md section 4 gives only 'lumps of 0.5-1.5 m are common'; the 0.9 m median is centred in that range): modelling range +-17 %, keeping the median well inside the 0.5-1.5 m clip range"
  geometric_std: "no documented uncertainty (the 1.4 of configs/material/frozen_oil_sand.yaml is an estimate, 'most of the mass between 0.5 and 1.5 m'): modelling range 1.25-1.6, from a narrow to a wide spread within that clip range"
  initial_payload_kg: "no documented distribution: modelling range from an empty body to half a pass left in it (carry-back of frozen material, or a part pass from the previous shovel); the load limit (initial payload plus every pass at most 120 % of the rated 218 t, Caterpillar's 10/10/20 payload policy) is checked separately"
