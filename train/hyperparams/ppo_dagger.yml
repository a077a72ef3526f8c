# PPO's policy on the DOVS grid (how soon each cell collides, over the DOVS planner's 5 s horizon), crossing-12,
# behind the shield, learned by imitating the DOVS planner alone: behaviour cloning, then DAgger rounds in which the
# agent drives and the planner labels the states it reaches (train.imitation). n_timesteps 0: no RL after it.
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

# The same recipe on the arcs family (pass --scenario arcs --n-obstacles 12): obstacles on circular arcs, whose turn
# rates the grid tracks as the planner and the shield do.
arcs-dovs:
  <<: *dagger
  observation_kwargs: {horizon: 5.0, n_v: 20, n_w: 40, margin: 0.03, encoding: time, track_obstacles: true}
