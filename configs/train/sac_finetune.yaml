# SAC fine-tuning on the full env (GentleDump-v2) of a model trained on the fast tier:
#   hislo-train --algo sac --env full --config configs/train/sac_finetune.yaml \
#       --init-from runs/sac-fast-seed0/best/best_model.zip --run runs/sac-finetune-seed0
#
# Why: the fast tier leaves out what the full env's discrete lumps do to spillage (the fast-
# tier agent spills 2.5 t per episode there and 5.0 t on the full env) and to the seat and
# bed-force features the agent reacts to, so its policy is not the full env's best
# (docs/training.md). The network is the fast tier's (128x128, it must match --init-from);
# otherwise the full env's SAC settings (configs/train/sac.yaml); 1.5e4 steps (about 220
# episodes on 2 envs) is what about 30 minutes of the full env on 2 cores buy; the first 1,000
# steps act at random (SB3's warm-up: a replay buffer of both the loaded policy's and random
# actions), then one gradient step per vector step.
hislo/GentleDump-v2:
  n_envs: 2
  n_timesteps: !!float 1.5e4
  policy: 'MlpPolicy'
  normalize: "{'norm_obs': True, 'norm_reward': False}"
  learning_rate: !!float 3e-4
  buffer_size: 100000
  batch_size: 256
  learning_starts: 1000
  train_freq: 1
  gradient_steps: 1
  n_steps: 10
  gamma: 0.999
  tau: 0.005
  ent_coef: 'auto'
  use_sde: False
  policy_kwargs: "dict(net_arch=[128, 128])"
