# PPO hyperparameters in rl-zoo3 format, keyed by env id.
#   python -m training.train --algo ppo --env drill_env/RopControl-v0
#   python -m rl_zoo3.train --algo ppo --env drill_env/RopControl-v0 --gym-packages drill_env \
#       --conf-file training/hyperparams/ppo.yml
# 64 envs x 256 steps = 16384 samples per update; observation and reward normalisation (VecNormalize).
# gamma 0.999 (a ~1000 s horizon, so bit wear-out minutes ahead still costs; episode: 1800 steps) and a linearly
# decaying learning rate: with gamma 0.995 or a constant rate the policy peaks after ~0.5M steps and then drifts to
# greedier setpoints that wear the bit out sooner (training/RESULTS_footage.md). ~4.5 min on 2 CPU cores.
drill_env/RopControl-v0: &ppo_default
  n_envs: 64
  n_timesteps: 1500000
  policy: 'MlpPolicy'
  normalize: "{'norm_obs': True, 'norm_reward': True}"
  n_steps: 256
  batch_size: 2048
  n_epochs: 10
  gamma: 0.999
  gae_lambda: 0.98
  learning_rate: 'lin_3e-4'
  ent_coef: 0.0
  clip_range: 0.2
  max_grad_norm: 0.5
  vf_coef: 0.5
  policy_kwargs: "dict(log_std_init=-0.7, net_arch=dict(pi=[64, 64], vf=[64, 64]), activation_fn=nn.Tanh)"

drill_env/RopControlRandom-v0:
  <<: *ppo_default
  n_timesteps: 10000000

drill_env/RopControlConnections-v0:
  <<: *ppo_default

# the distributed string in a J-well: ~15x the substep cost of the lumped env (benchmarks/bench_deviated.py)
drill_env/RopControlDeviated-v0:
  <<: *ppo_default
  n_envs: 16
