# GentleDumpFast-v0: the reduced-order tier's parameters. The load-model values are
# written by `hislo-fit-fast` (see provenance); the payload grid is a modelling choice.
payload_step_kg: 2000.0
steel_timeconst_s: 0.008
material_timeconst_s: 0.03
restitution: 0.135
pile_repose_deg: 37.0
material_contact_height_m: 0.3
spill_fraction: 0.0
spill_per_mps: 0.005
door_throughput_kg_per_s: 31000.0
provenance:
  status: "starting values, not fitted: the full env's own contact time constants and angle of repose"
sources:
  payload_step_kg: "modelling choice: the linear truck is linearised every 2 t of payload (a truck of 160-380 t: neighbouring grid points differ by at most 0.8 % in a natural frequency, so the nearest one used is within 0.4 %, tests/test_fast_tier.py)"
  steel_timeconst_s: "configs/material/frozen_oil_sand.yaml on_steel (starting value of the fit)"
  material_timeconst_s: "configs/material/frozen_oil_sand.yaml on_pile (starting value of the fit)"
  restitution: "the critically damped MuJoCo contact releases a lump at e^-2 = 0.135 of its impact speed (starting value of the fit)"
  pile_repose_deg: "configs/material/frozen_oil_sand.yaml angle_of_repose_deg (starting value of the fit)"
  material_contact_height_m: "modelling choice: a lump lands on material, not steel, once the heap under it is a third of a median lump (0.9 m) high"
  spill_fraction: "starting value of the fit"
  spill_per_mps: "starting value of the fit"
  door_throughput_kg_per_s: "starting value of the fit: the full env's impulse passes take about 3.5 s over the truck (docs/results/fidelity_full_rows.jsonl), 100 t in about 3.25 s of flow"
  provenance: "written by hislo-fit-fast"
