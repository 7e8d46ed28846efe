# Soft summer oil sands: bitumen thins, the floor yields (Diss. sections 6.2, 7.2).
name: soft oil sand (summer)
youngs_modulus_pa: 2.0e7
poisson_ratio: 0.35
density_kg_per_m3: 1900.0
contact_radius_m: 0.54
sources:
  name: "Diss. section 6.2 (soft ground in summer, viscous bitumen) and section 7.2"
  youngs_modulus_pa: "estimate: loose, bitumen-softened sand (10-50 MPa)"
  poisson_ratio: "estimate: loose sand"
  density_kg_per_m3: "hislo-facts.md section 4 (loose density 1.6-1.8 t/m^3, bank 2.0-2.1): in between"
  contact_radius_m: "estimate: as in frozen.yaml"
