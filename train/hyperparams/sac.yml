# SAC hyperparameters, rl-baselines3-zoo's format, keyed by scenario (SCENARIO-OBS, default-OBS, SCENARIO, default).
# From the zoo's continuous-control SAC (auto entropy, gamma 0.98, tau 0.02, a 256-sample batch).
default: &default
  n_envs: 4
  n_timesteps: 500000
  policy: MultiInputPolicy
  normalize: {norm_obs: true, norm_reward: false}
  learning_rate: 7.3e-4
  buffer_size: 300000
  batch_size: 256
  ent_coef: auto
  gamma: 0.98
  tau: 0.02
  train_freq: 8
  gradient_steps: 8
  learning_starts: 10000
  policy_kwargs: {net_arch: [256, 256]}
  env_kwargs:
    reward_weights: {progress: 1.0, goal: 10.0, collision: -10.0, time: -0.1}

crossing:
  <<: *default

default-dovs: &dovs
  <<: *default
  policy: MlpPolicy
  normalize: false
  observation_kwargs: {horizon: 3.0, n_v: 20, n_w: 40, margin: 0.03}

crossing-dovs:
  <<: *dovs
