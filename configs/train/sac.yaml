# SAC on GentleDump-v0 in rl-baselines3-zoo's format (keyed by the env id), read by
# `hislo-train --algo sac` and by `python -m rl_zoo3.train --algo sac ... -conf configs/train/sac.yaml`.
#
# Why these values: off-policy SAC reuses every env step (the env is the expensive part:
# ~10 ms per 0.1 s control step), so it suits a budget of ~10^5 steps; 2 envs feed the
# replay buffer, one gradient step per env step; gamma 0.99 covers a pass (10 s);
# observations are normalised (VecNormalize), rewards not (SAC's entropy tuning adapts).
hislo/GentleDump-v0:
  n_envs: 2
  n_timesteps: !!float 7.2e4
  policy: 'MlpPolicy'
  normalize: "{'norm_obs': True, 'norm_reward': False}"
  learning_rate: !!float 3e-4
  buffer_size: 200000
  batch_size: 256
  learning_starts: 2000
  train_freq: 1
  gradient_steps: 1
  gamma: 0.99
  tau: 0.005
  ent_coef: 'auto'
  use_sde: False
  policy_kwargs: "dict(net_arch=[128, 128])"
