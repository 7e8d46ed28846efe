# Frozen oil sand (winter): hard lumps of 0.5-1.5 m (hislo-facts.md section 4), as spheres.
name: frozen oil sand lumps
particle_density_kg_per_m3: 2050.0
bulk_density_kg_per_m3: 1700.0
median_diameter_m: 0.9
geometric_std: 1.4
min_diameter_m: 0.5
max_diameter_m: 1.5
angle_of_repose_deg: 37.0
on_steel:
  timeconst_s: 0.008
  damping_ratio: 1.0
  sliding_friction: 0.5
  torsional_friction_m: 0.3
  rolling_friction_m: 0.3
on_material:
  timeconst_s: 0.015
  damping_ratio: 1.0
  sliding_friction: 0.7
  torsional_friction_m: 0.3
  rolling_friction_m: 0.3
on_pile:
  timeconst_s: 0.03
  damping_ratio: 1.0
  sliding_friction: 0.8
  torsional_friction_m: 0.3
  rolling_friction_m: 0.3
sources:
  name: "project label"
  particle_density_kg_per_m3: "hislo-facts.md section 4: bank density 2.0-2.1 t/m^3 (a frozen lump is intact bank material)"
  bulk_density_kg_per_m3: "hislo-facts.md section 4: loose density 1.6-1.8 t/m^3 (used for the pile volume and the door's exit speed)"
  median_diameter_m: "hislo-facts.md section 4 (frozen lumps of 0.5-1.5 m are common): log-normal centred in that range"
  geometric_std: "estimate: most of the mass between 0.5 and 1.5 m"
  min_diameter_m: "hislo-facts.md section 4; finer material rides with the smallest lumps (docs/environment.md)"
  max_diameter_m: "hislo-facts.md section 4"
  angle_of_repose_deg: "estimate: loose angular broken rock and frozen lumps stand at about 35-40 degrees; the pile columns slump to it"
  on_steel: "modelling choice (docs/environment.md, contacts): an 8 ms critically damped contact, a frozen lump crushing on a steel liner; the ~20 Hz it implies sits inside the ISO 2631 band on purpose; friction of sand on steel about 0.5; rolling and torsional resistance of 0.3 m (the lever arm of an angular lump tipping over its edge, about two thirds of a median lump's radius) stand in for angular shapes: with 0.1 m, 5-20 t of every 200 t rolled out of the open tail (docs/environment.md)"
  on_material: "modelling choice (docs/environment.md, contacts): lump on lump, softer (15 ms) and rougher (0.7), same rolling resistance (0.3 m)"
  on_pile: "modelling choice (docs/environment.md, contacts): lump on settled material, the granular bed that cushions later passes (30 ms, critically damped, 0.8, rolling resistance 0.3 m)"
