# GentleDumpFast-v2 with the slope landing and the full env's door (landing_model: slope, door_model: placement):
# the fast tier's parameters, written by hislo-fit-fast (see provenance), starting from configs/fast/slope.yaml
# with door_model: placement.
payload_step_kg: 2000.0
steel_timeconst_s: 0.008
material_timeconst_s: 0.015
restitution: 0.08554601466056587
pile_repose_deg: 44.23965123800292
material_contact_height_m: 0.3
spill_model: impact_speed
spill_fraction: 0.0
spill_per_mps: 0.0020212531639312832
spill_logit_intercept: 0.0
spill_logit_per_body_t: 0.0
spill_logit_per_forward_m: 0.0
spill_logit_per_radius_m: 0.0
door_throughput_kg_per_s: 32852.28194948715
door_model: placement
landing_model: slope
roll_accel_mps2: 2.00837268330897
slope_speed_fraction: 0.4745532549409436
provenance:
  command: hislo-fit-fast --start slope_placement --fit restitution pile_repose_deg spill_per_mps roll_accel_mps2 slope_speed_fraction
    --vdv-z-weight 1 --seeds 100 101 102 103 104 105 106 107 108 109 110 111 --max-evals 120 --out configs/fast/slope_placement.yaml
    --no-progress
  fit_seeds: 100 101 102 103 104 105 106 107 108 109 110 111
  policies: constant:rate_fraction=0.2,height_m=1.8; constant:rate_fraction=0.5,height_m=4.5; constant:rate_fraction=1.0,height_m=3.0;
    feathered:height_m=2.0,start_fraction=0.1,end_fraction=1.0; feathered:height_m=3.0,start_fraction=0.2,end_fraction=0.8;
    impulse; lower-then-release:height_m=2.0,rate_fraction=0.5; lower-then-release:height_m=3.5,rate_fraction=1.0; random
  fitted: restitution, pile_repose_deg, spill_per_mps, roll_accel_mps2, slope_speed_fraction
  loss: 0.02608 (start 0.03060, 121 evaluations, 339 s)
  fit_errors: seat_vdv_total 13.8 %, seat_aw_z_mps2 11.9 %, bed_force_peak_n 28.5 %, seat_vdv_z 13.9 %, loading_time_s 0.8
    %, spilled_kg 207.8 %
  mujoco: 4.1.0
  date: '2026-12-25'
sources:
  slope_speed_fraction: fitted by hislo-fit-fast to full-env episodes (seeds 100 101 102 103 104 105 106 107 108 109 110 111),
    bounded to [0, 0.714286]
  payload_step_kg: 'modelling choice: the linear truck is linearised every 2 t of payload (a truck of 160-380 t: neighbouring
    grid points differ by at most 0.8 % in a natural frequency, so the nearest one used is within 0.4 %, tests/test_fast_tier.py)'
  steel_timeconst_s: 'the full env''s own (configs/material/frozen_oil_sand.yaml on_steel.timeconst_s, the MuJoCo solref of
    a lump on the body''s steel): the fast tier''s pulse is that critically damped contact (not fitted: tests/test_fast_tier.py
    keeps the two equal)'
  material_timeconst_s: 'the full env''s own (configs/material/frozen_oil_sand.yaml on_material.timeconst_s, lump on lump):
    the fast tier''s pulse on material is that critically damped contact (not fitted: tests/test_fast_tier.py keeps the two
    equal)'
  restitution: fitted by hislo-fit-fast to full-env episodes (seeds 100 101 102 103 104 105 106 107 108 109 110 111), bounded
    to [0, 0.8]
  pile_repose_deg: fitted by hislo-fit-fast to full-env episodes (seeds 100 101 102 103 104 105 106 107 108 109 110 111),
    bounded to [25, 45]
  material_contact_height_m: 'modelling choice: a lump lands on material, not steel, once the heap under it is a third of
    a median lump (0.9 m) high'
  spill_fraction: 'modelling choice, not fitted: 0, so a lump''s chance to spill grows from zero with its impact speed (spill_per_mps,
    fitted)'
  spill_per_mps: fitted by hislo-fit-fast to full-env episodes (seeds 100 101 102 103 104 105 106 107 108 109 110 111), bounded
    to [0, 0.05]
  door_throughput_kg_per_s: 'unused (door_model placement: the door lets out what the stream clears); configs/fast/slope.yaml''s
    fitted value kept'
  provenance: written by hislo-fit-fast
  spill_model: 'GentleDumpFast-v2''s: a landing lump spills with a probability growing with its impact speed (spill_fraction,
    spill_per_mps); configs/fast/logistic_spill.yaml has the per-lump fit to the full env''s traces instead (docs/environment.md,
    "What spills")'
  spill_logit_intercept: unused (spill_model impact_speed)
  spill_logit_per_body_t: unused (spill_model impact_speed)
  spill_logit_per_forward_m: unused (spill_model impact_speed)
  spill_logit_per_radius_m: unused (spill_model impact_speed)
  landing_model: 'modelling choice: bench/wrench_replay.py finds the seat''s x and y exposure in the horizontal load on the
    body, which the vertical landing leaves out'
  roll_accel_mps2: fitted by hislo-fit-fast to full-env episodes (seeds 100 101 102 103 104 105 106 107 108 109 110 111),
    bounded to [-4, 4]
  door_model: 'the full env''s door (hislo_env.simulation.loading, LoadingSim._launch): a lump leaves at the first of DOOR_CANDIDATES
    random places in the opening clear of the lumps in flight by LUMP_GAP_M, or waits DOOR_RETRY_STEPS physics steps; the
    fitted door_throughput_kg_per_s is then unused (docs/environment.md, "The full env''s door on the fast tier")'
