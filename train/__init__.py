"""Training stable-baselines3 agents on the dovs_gym env: ``python -m train``.

- `train.config`: the hyperparameter files (``hyperparams/ALGO.yml``, rl-baselines3-zoo's format) and config.yml.
- `train.observations`: what the agents learn from: the raw Dict, or the DOVS as a (v, w) grid.
- `train.run`: one training run (vectorised envs, normalisation, checkpoints, resume, TensorBoard).
- `train.callbacks`: the harness's success and collision rates during training.
- `train.agent`: `load_agent`, a saved agent as a policy of the harness.
- `train.agents/`: the agents the project ships, each ``NAME.zip`` beside ``NAME.config.yml``.
"""
