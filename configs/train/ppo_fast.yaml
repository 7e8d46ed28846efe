# PPO for the fast tier's batched vector env (`hislo-train --algo ppo --env fast --config
# configs/train/ppo_fast.yaml`), keyed by the fast tier's id, so that rl-zoo's
# `python -m rl_zoo3.train --env hislo/GentleDumpFast-v2 -conf <this file>` finds it too
# (hislo-train also reads a fast-tier entry keyed by the contract's env id, hislo/GentleDump-v2).
#
# Why these values: the batch steps 32 envs at once for about the cost of a few single envs,
# so a rollout of 32 x 256 steps is cheap; 10 epochs of minibatches of 1,024 on it; otherwise
# the full env's PPO settings (configs/train/ppo.yaml: gamma 0.999, VecNormalize, 64x64 tanh).
hislo/GentleDumpFast-v2:
  n_envs: 32
  n_timesteps: !!float 1.5e6
  policy: 'MlpPolicy'
  normalize: "{'norm_obs': True, 'norm_reward': True, 'gamma': 0.999}"
  n_steps: 256
  batch_size: 1024
  n_epochs: 10
  gamma: 0.999
  gae_lambda: 0.95
  learning_rate: !!float 3e-4
  clip_range: 0.2
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  policy_kwargs: "dict(net_arch=dict(pi=[64, 64], vf=[64, 64]), log_std_init=-0.5, ortho_init=True)"
