"""Training and evaluation of drilling controllers with Stable-Baselines3.

* :mod:`training.train` — ``python -m training.train --algo ppo|sac|td3 --env drill_env/RopControl-v0 …``:
  zoo-format hyperparameters (:mod:`training.zoo`, ``training/hyperparams/*.yml``), the batched SB3 VecEnv
  (:mod:`training.vec_env`), VecNormalize, TensorBoard, EvalCallback, atomic checkpoints and ``--resume``
  (:mod:`training.callbacks`), a run folder with the resolved config, command line and seeds.
* :mod:`training.evaluate` — ``python -m training.evaluate``: baselines and saved models over held-out seeds,
  CSV / Markdown tables with 95 % intervals, estimator-induced regret, figures.
* :mod:`training.cli` — the ``drill-env train`` and ``drill-env evaluate`` sub-commands.

Results: the task suite v1, ``training/RESULTS.md`` (:mod:`training.suite_benchmark`); learned agents against
the classical baselines by footage rate on ``default`` and ``random``, ``training/RESULTS_footage.md``.
"""
