# TD3 hyperparameters, rl-baselines3-zoo's format, keyed by scenario (SCENARIO-OBS, default-OBS, SCENARIO, default).
# From the zoo's continuous-control TD3 (Gaussian exploration noise 0.1, gamma 0.98, a 256-sample batch).
default: &default
  n_envs: 4
  n_timesteps: 500000
  policy: MultiInputPolicy
  normalize: {norm_obs: true, norm_reward: false}
  noise_type: normal
  noise_std: 0.1
  learning_rate: 1.0e-3
  buffer_size: 200000
  batch_size: 256
  gamma: 0.98
  train_freq: 8
  gradient_steps: 8
  learning_starts: 10000
  policy_kwargs: {net_arch: [400, 300]}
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
