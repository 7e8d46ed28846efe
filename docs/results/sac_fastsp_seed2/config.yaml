algo: sac
env_id: hislo/GentleDumpFast-v2
tier: fast
preference_time_cost_per_s: null
seed: 2
n_envs: 16
n_timesteps: 200000
eval:
  freq_steps: 20000
  episodes: 32
  seed_offset: 1000002
checkpoint_freq_steps: 20000
state_every_s: 300.0
hyperparameters:
  n_envs: 16
  n_timesteps: 200000.0
  policy: MlpPolicy
  normalize: '{''norm_obs'': True, ''norm_reward'': False}'
  learning_rate: 0.0003
  buffer_size: 300000
  batch_size: 256
  learning_starts: 5000
  train_freq: 1
  gradient_steps: 4
  n_steps: 10
  gamma: 0.999
  tau: 0.005
  ent_coef: auto
  use_sde: false
  policy_kwargs: dict(net_arch=[128, 128])
env_config:
  truck: cat793d
  ground: frozen
  operator: boileau_rakheja
  material: frozen_oil_sand
  shovel: ph4100xpc
  simulation: env
  n_passes: 2
  control_period_s: 0.1
  absorb_settled: true
  n_lumps: 60
  settle_speed_mps: 0.3
  settled_seat_rms_mps2: 0.05
  settle_time_limit_s: 30.0
  pass_time_limit_s: 20.0
  max_episode_steps: 1000
  reward:
    measure: vdv
    exposure_scale: 1.0
    time_cost_per_s: 0.5
    spill_cost_per_t: 0.2
versions:
  python: 3.11.7
  hislo_env: 0.5.0
  mujoco: 4.1.0
  gymnasium: 1.2.2
  stable_baselines3: 2.9.2
  torch: 2.13.0+cpu
  numpy: 2.4.6
command: /root/.pyenv/versions/3.11.7/bin/hislo-train --algo sac --seed 2 --fast slope_placement
  --run runs/sac-fastsp-seed2 --eval-freq 20000 --eval-episodes 32 --no-progress
started: '2026-12-25T15:13:56'
init_from: null
randomize: null
fast_config: slope_placement
