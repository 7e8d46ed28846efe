# Elastic half-space under each tire contact patch (docs/truck_model.md, ground).
# Frozen oil-sands loading floor in winter: the dissertation's load case (worst case:
# the hard floor reflects the shock back into the truck, Diss. section 1.6.1).
name: frozen oil sand (winter)
youngs_modulus_pa: 1.0e9
poisson_ratio: 0.30
density_kg_per_m3: 2050.0
contact_radius_m: 0.54
sources:
  name: "Diss. section 1.6.1 and Kumar's winter measurements (Diss. section 6.2)"
  youngs_modulus_pa: "estimate: order of magnitude of frozen dense sand at a few degrees below zero (0.5-5 GPa); the dissertation's value is not usable (A.3 implies a stiffness, not a modulus)"
  poisson_ratio: "estimate: frozen granular soil"
  density_kg_per_m3: "hislo-facts.md section 4 (bank density 2.0-2.1 t/m^3)"
  contact_radius_m: "estimate: 630 kN rated rear-tire load on a contact pressure of about 0.7 MPa (inflation pressure) gives 0.91 m^2, radius of the equal-area circle"
