# Oil-sands floor in spring thaw ("medium-hard", Diss. Appendix B).
name: medium oil sand (thawing)
youngs_modulus_pa: 1.0e8
poisson_ratio: 0.30
density_kg_per_m3: 2000.0
contact_radius_m: 0.54
sources:
  name: "Diss. Appendix B (medium-hard ground, Figure B.9)"
  youngs_modulus_pa: "estimate: dense sand, unfrozen (50-200 MPa)"
  poisson_ratio: "estimate: dense sand"
  density_kg_per_m3: "hislo-facts.md section 4 (bank density 2.0-2.1 t/m^3)"
  contact_radius_m: "estimate: as in frozen.yaml"
