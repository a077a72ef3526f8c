# train/hyperparams/ppo_dagger.yml with frame_stack: 2 (the grids of the last two periods side by side); tried, not shipped: results/sweeps/frame-stack.md
crossing-dovs: &dagger
  n_envs: 2
  n_timesteps: 0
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
  policy_kwargs: {net_arch: {pi: [256, 256], vf: [256, 128]}, activation_fn: tanh, log_std_init: -1.0}
  observation_kwargs: {horizon: 5.0, n_v: 20, n_w: 40, margin: 0.03, encoding: time}
  frame_stack: 2
  env_kwargs:
    reward_weights: {progress: 1.0, goal: 10.0, collision: -10.0, time: -0.3}
  pretrain:
    policy: dovs
    episodes: 100
    epochs: 40
    seed: 3000000
    dagger_rounds: 16
    dagger_episodes: 40
    dagger_epochs: 15
arcs-dovs:
  <<: *dagger
  observation_kwargs: {horizon: 5.0, n_v: 20, n_w: 40, margin: 0.03, encoding: time, track_obstacles: true}
