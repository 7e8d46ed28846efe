# P&H 4100XPC class rope shovel loading a CAT 793D.
name: P&H 4100XPC class rope shovel
pass_mass_kg: 100000.0
max_release_rate_kg_per_s: 50000.0
door_opening_time_s: 0.5
door_length_m: 4.0
door_width_m: 4.4
hoist_speed_mps: 1.0
max_door_height_above_ground_m: 9.0
min_height_above_floor_m: 1.8
pile_clearance_m: 1.8
swing_dig_swing_s: 35.0
spot_noise_m: 0.3
sources:
  name: "project label"
  pass_mass_kg: "Diss. section 6.2 (Kumar's 100 t pass) and section 1.1 (100-ton passes); hislo-facts.md section 3 (100-110 t)"
  max_release_rate_kg_per_s: "the dissertation dumps a pass in 3 s (section 3.1); the door passes up to 50 t/s, and with lumps clearing the opening a full pass takes about 3.5 s of flow (docs/environment.md)"
  door_opening_time_s: "estimate: the bottom door drops open by gravity, damped by snubbers (hislo-facts.md section 3)"
  door_length_m: "estimate: bottom door nearly as long as a 45-60 m^3 dipper (a 4100XPC dipper is about 4.3-4.9 m wide)"
  door_width_m: "estimate: bottom door nearly as wide as the dipper"
  hoist_speed_mps: "estimate: rope-shovel hoist speed near a full dipper"
  max_door_height_above_ground_m: "estimate: maximum dumping height of a 4100XPC is about 9 m (hislo-facts.md section 3: up to ~12 m by variant)"
  min_height_above_floor_m: "modelling choice: the door stays the largest lump's diameter (1.5 m, configs/material) plus 0.3 m above the floor, so every lump can leave it (lower, the flow would choke and lumps would start inside the floor)"
  pile_clearance_m: "modelling choice: likewise above the material under the door (the largest lump's 1.5 m plus 0.3 m)"
  swing_dig_swing_s: "Diss. section 3.1 (35 s to swing back, load and swing over)"
  spot_noise_m: "estimate: how precisely an operator spots the dipper over the body"
