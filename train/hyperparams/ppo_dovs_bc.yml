# PPO on the DOVS grid, crossing-6, cloned from the DOVS planner first (behaviour cloning, train.imitation): the
# hyperparameters of the shipped ppo_dovs_bc (its 200,000-step checkpoint, picked on validation seeds).
crossing-dovs:
  n_envs: 8
  n_timesteps: 300000
  policy: MlpPolicy
  normalize: false
  n_steps: 256
  batch_size: 256
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  learning_rate: 3.0e-4
  clip_range: 0.2
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  policy_kwargs: {net_arch: {pi: [256, 128], vf: [256, 128]}, activation_fn: tanh, log_std_init: -1.0}
  observation_kwargs: {horizon: 3.0, n_v: 20, n_w: 40, margin: 0.03}
  env_kwargs:
    reward_weights: {progress: 1.0, goal: 10.0, collision: -10.0, time: -0.1}
  pretrain: {policy: dovs, episodes: 200, epochs: 30, seed: 3000000}
