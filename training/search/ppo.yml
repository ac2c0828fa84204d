# Search space for `python -m training.tune --space training/search/ppo.yml` (format: training/tune.py).
# PPO on the default scenario: learning rate, discount, rollout length, entropy bonus, and the reward weights of
# the stick-slip, torque and bit-bounce penalties. Trials are compared on the held-out footage rate (metres per
# hour of the scenario: independent of the reward weights, and zero after a torque trip or a worn-out bit).
# ASHA stops the trailing half of the trials at 100k and 200k steps. Measured: 4 trials in 105 s on 2 shared cores
# (one trial ran the full 300k steps in 87 s, three were stopped at 100k).
algo: ppo
env: drill_env/RopControl-v0
timesteps: 300000
n_envs: 16
eval_freq: 50000
eval_episodes: 4
metric: rop_true_m_per_h
mode: max
scheduler: {type: asha, grace_period: 2, reduction_factor: 2}
hyperparams:
  learning_rate: {loguniform: [1.0e-4, 1.0e-3]}
  gamma: {choice: [0.995, 0.999]}
  n_steps: {choice: [128, 256]}
  batch_size: 1024
  ent_coef: {uniform: [0.0, 0.01]}
rewards:
  vibration: {uniform: [0.0, 1.0]}
  torque: {uniform: [0.5, 4.0]}
  bounce: {uniform: [0.0, 2.0]}
