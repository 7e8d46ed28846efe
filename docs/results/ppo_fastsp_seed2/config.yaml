algo: ppo
env_id: hislo/GentleDumpFast-v2
tier: fast
preference_time_cost_per_s: null
seed: 2
n_envs: 32
n_timesteps: 1500000
eval:
  freq_steps: 100000
  episodes: 32
  seed_offset: 1000002
checkpoint_freq_steps: 20000
state_every_s: 300.0
hyperparameters:
  n_envs: 32
  n_timesteps: 1500000.0
  policy: MlpPolicy
  normalize: '{''norm_obs'': True, ''norm_reward'': True, ''gamma'': 0.999}'
  n_steps: 256
  batch_size: 1024
  n_epochs: 10
  gamma: 0.999
  gae_lambda: 0.95
  learning_rate: 0.0003
  clip_range: 0.2
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  policy_kwargs: dict(net_arch=dict(pi=[64, 64], vf=[64, 64]), log_std_init=-0.5,
    ortho_init=True)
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
  gymnasium: 1.4.0
  stable_baselines3: 2.9.2
  torch: 2.13.0+cpu
  numpy: 2.4.6
command: /root/.pyenv/versions/3.11.7/bin/hislo-train --algo ppo --seed 2 --fast slope_placement
  --run runs/ppo-fastsp-seed2 --eval-freq 100000 --eval-episodes 32 --no-progress
started: '2026-12-25T12:54:11'
init_from: null
randomize: null
fast_config: slope_placement
