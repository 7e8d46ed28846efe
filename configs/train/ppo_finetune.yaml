# PPO fine-tuning on the full env (GentleDump-v2) of a model trained on the fast tier:
#   hislo-train --algo ppo --env full --config configs/train/ppo_finetune.yaml --no-subproc \
#       --init-from docs/results/ppo_fastv2_seed2/best/best_model.zip --run runs/ppo-finetune-seed2 \
#       --seed 2 --eval-freq 2500 --eval-episodes 8 --checkpoint-freq 2500
#
# Why: the fast tier spills less than the full env under an agent (2.3-2.5 t against 2.8-4.5 t
# per episode, docs/training.md), and spillage is most of what separates the best agent from
# the oracle; only the full env's lumps teach it. The network is the fast tier's (64x64, it must
# match --init-from). One env (one core: the full env costs ~16 env steps/s per core); a
# rollout of 512 steps is ~7 episodes; a small learning rate and clip range (1e-4, 0.1) and 5
# epochs keep the updates near the pretrained policy while its value function adapts to the
# full env's returns; 2e4 steps (about 270 episodes) is what about 30 minutes of one core buy.
# Selection: every 2,500 steps on 8 full-env episodes of seeds 1,000,002+i (not the held-out
# 1000-1019 on which the model is scored).
hislo/GentleDump-v2:
  n_envs: 1
  n_timesteps: !!float 2e4
  policy: 'MlpPolicy'
  normalize: "{'norm_obs': True, 'norm_reward': True, 'gamma': 0.999}"
  n_steps: 512
  batch_size: 128
  n_epochs: 5
  gamma: 0.999
  gae_lambda: 0.95
  learning_rate: !!float 1e-4
  clip_range: 0.1
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  policy_kwargs: "dict(net_arch=dict(pi=[64, 64], vf=[64, 64]), log_std_init=-0.5, ortho_init=True)"
