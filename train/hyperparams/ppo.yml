# PPO hyperparameters, rl-baselines3-zoo's format, keyed by scenario (SCENARIO-OBS first, then default-OBS, then
# SCENARIO, then default). Started from the zoo's continuous-control PPO (normalize, 2048 steps a rollout, gae_lambda 0.95,
# 10 epochs, clip 0.2), with larger minibatches so that one update costs less than its rollout on 2 cores.
default: &default
  n_envs: 8
  n_timesteps: 1000000
  policy: MultiInputPolicy
  normalize: {norm_obs: true, norm_reward: false}
  n_steps: 256            # per env: 8 x 256 = 2048 env steps a rollout [-]
  batch_size: 256
  n_epochs: 10
  gamma: 0.99             # 100 steps = 20 s of look-ahead at dt 0.2 s
  gae_lambda: 0.95
  learning_rate: 3.0e-4
  clip_range: 0.2
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  policy_kwargs: {net_arch: {pi: [128, 128], vf: [128, 128]}, activation_fn: tanh}
  env_kwargs:
    # progress [per m], goal and collision [once], time [per s]: the env's defaults, written out to be tuned
    reward_weights: {progress: 1.0, goal: 10.0, collision: -10.0, time: -0.1}

crossing:
  <<: *default
  n_timesteps: 3000000

# The DOVS grid (RL-DOVS): 20 x 40 cells of the collision model over a 3 s horizon, plus goal and velocity.
# Its entries are already of order 1 (the grid is 0/1), so no normalisation.
default-dovs: &dovs
  <<: *default
  n_timesteps: 1000000
  policy: MlpPolicy
  normalize: false
  policy_kwargs: {net_arch: {pi: [256, 128], vf: [256, 128]}, activation_fn: tanh}
  observation_kwargs: {horizon: 3.0, n_v: 20, n_w: 40, margin: 0.03}

crossing-dovs:
  <<: *dovs
