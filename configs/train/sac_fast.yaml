# SAC for the fast tier's batched vector env (`hislo-train --algo sac --env fast --config
# configs/train/sac_fast.yaml`), keyed by the fast tier's id, so that rl-zoo's
# `python -m rl_zoo3.train --env hislo/GentleDumpFast-v2 -conf <this file>` finds it too
# (hislo-train also reads a fast-tier entry keyed by the contract's env id, hislo/GentleDump-v2).
#
# Why these values: the full env's SAC settings (configs/train/sac.yaml: gamma 0.999, 10-step
# returns, VecNormalize on the observations, 128x128), with the batch feeding the replay buffer:
# 16 fast-tier envs step together for about the cost of one, so the gradient steps are the
# cost (about 15 ms each on one shared core: hislo-train on a 8,000-step smoke run); 4 gradient
# steps per vector step (16 transitions, a replay ratio of 0.25) and 2e5 steps (about 3,000
# episodes, four times the full env's run) keep a seed within about 15 minutes of one core.
hislo/GentleDumpFast-v2:
  n_envs: 16
  n_timesteps: !!float 2e5
  policy: 'MlpPolicy'
  normalize: "{'norm_obs': True, 'norm_reward': False}"
  learning_rate: !!float 3e-4
  buffer_size: 300000
  batch_size: 256
  learning_starts: 5000
  train_freq: 1
  gradient_steps: 4
  n_steps: 10
  gamma: 0.999
  tau: 0.005
  ent_coef: 'auto'
  use_sde: False
  policy_kwargs: "dict(net_arch=[128, 128])"
