# The fast tier with the logistic spill model (an option of GentleDumpFast-v2), written by hislo-fit-fast (see provenance).
payload_step_kg: 2000.0
steel_timeconst_s: 0.008
material_timeconst_s: 0.015
restitution: 0.09639505585067108
pile_repose_deg: 43.82299712761932
material_contact_height_m: 0.3
spill_model: logistic
spill_fraction: 0.0
spill_per_mps: 0.0
spill_logit_intercept: -13.521054540896156
spill_logit_per_body_t: 0.01916678189569228
spill_logit_per_forward_m: -2.6276997035758667
spill_logit_per_radius_m: 8.4211237836322
door_throughput_kg_per_s: 30091.880438042863
provenance:
  command: hislo-fit-fast --seeds 100 101 102 103 104 105 106 107 108 109 110 111 --out configs/fast/default.yaml --max-evals
    80
  fit_seeds: 100 101 102 103 104 105 106 107 108 109 110 111
  policies: constant:rate_fraction=0.2,height_m=1.8; constant:rate_fraction=0.5,height_m=4.5; constant:rate_fraction=1.0,height_m=3.0;
    feathered:height_m=2.0,start_fraction=0.1,end_fraction=1.0; feathered:height_m=3.0,start_fraction=0.2,end_fraction=0.8;
    impulse; lower-then-release:height_m=2.0,rate_fraction=0.5; lower-then-release:height_m=3.5,rate_fraction=1.0; random
  fitted: restitution, pile_repose_deg, door_throughput_kg_per_s
  loss: 0.02637 (start 0.02727, 81 evaluations, 453 s)
  fit_errors: seat_vdv_total 13.8 %, seat_aw_z_mps2 11.6 %, bed_force_peak_n 28.5 %, seat_vdv_z 15.1 %, loading_time_s 0.7
    %, spilled_kg 155.4 %
  mujoco: 4.1.0
  date: '2026-12-24'
  spill_fit: 'hislo-fit-fast --spill --start logistic_spill --seeds 100 101 102 103 104 105 106 107 --out configs/fast/logistic_spill.yaml
    --no-progress: 12701 lumps (136 spilled) of 72 full-env episodes, seeds 100 101 102 103 104 105 106 107; standard errors
    intercept 0.682, body_t 0.00216, forward_m 0.235, radius_m 0.715; impact speed, if added: +0.209 +- 0.120 per m/s; MuJoCo
    4.1.0; 2026-12-24; 0 s'
sources:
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
  door_throughput_kg_per_s: fitted by hislo-fit-fast to full-env episodes (seeds 100 101 102 103 104 105 106 107 108 109 110
    111), bounded to [15000, 50000]
  provenance: written by hislo-fit-fast
  spill_logit_intercept: fitted per lump by hislo-fit-fast --spill (logistic, maximum likelihood) to the full env's lump traces
    (seeds 100 101 102 103 104 105 106 107, docs/results/spill_traces.jsonl)
  spill_logit_per_body_t: fitted per lump by hislo-fit-fast --spill (logistic, maximum likelihood) to the full env's lump
    traces (seeds 100 101 102 103 104 105 106 107, docs/results/spill_traces.jsonl)
  spill_logit_per_forward_m: fitted per lump by hislo-fit-fast --spill (logistic, maximum likelihood) to the full env's lump
    traces (seeds 100 101 102 103 104 105 106 107, docs/results/spill_traces.jsonl)
  spill_logit_per_radius_m: fitted per lump by hislo-fit-fast --spill (logistic, maximum likelihood) to the full env's lump
    traces (seeds 100 101 102 103 104 105 106 107, docs/results/spill_traces.jsonl)
  spill_model: 'the per-lump logistic fit to the full env''s lump traces (hislo-fit-fast --spill; docs/environment.md, "What
    spills"): an option of GentleDumpFast-v2 (gym.make(..., fast="logistic_spill")), not its default: agents trained with
    it transferred worse to the full env (docs/training.md)'
  spill_fraction: unused (spill_model logistic)
  spill_per_mps: unused (spill_model logistic)
