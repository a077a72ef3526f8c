algo: ppo
env_id: dovs_gym/DynamicObstacles-v0
env_kwargs:
  reward_weights: {progress: 1.0, goal: 10.0, collision: -10.0, time: -0.3}
  scenario: crossing
  n_obstacles: 12
observation:
  type: dovs
  params: {horizon: 3.0, n_v: 20, n_w: 40, margin: 0.03}
normalize: false
shield:
  options: {}
  penalty: 0.0
  settings: {kind: dovs, horizon: 2.8333333333333335, wheel_steps: 9, track_obstacles: true}
n_envs: 8
vec_env: subproc
seed: 0
timesteps: 300000
hyperparams_file: /tmp/sweeps/c12-shield-time/trial-000/hyperparams.yml
hyperparams_key: crossing-dovs
hyperparams:
  n_envs: 8
  n_timesteps: 1000000
  policy: MlpPolicy
  normalize: false
  n_steps: 256
  batch_size: 256
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  learning_rate: 0.0003
  clip_range: 0.2
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  policy_kwargs:
    net_arch:
      pi: [256, 128]
      vf: [256, 128]
    activation_fn: tanh
  env_kwargs:
    reward_weights: {progress: 1.0, goal: 10.0, collision: -10.0, time: -0.3}
  observation_kwargs: {horizon: 3.0, n_v: 20, n_w: 40, margin: 0.03}
eval: {every: 100000, episodes: 30, seed: 1000000}
checkpoint_every: 100000
versions: {python: 3.11.7, dovs-gym: 0.1.0, stable-baselines3: 2.9.2, torch: 2.13.0+cpu, gymnasium: 1.4.0, numpy: 2.4.6, scipy: 1.17.1,
  pymunk: 7.4.0}
command: python -m train sweep (trial 0 of c12-shield-time)
status: done
trained_timesteps: 301056
wall_time_s: 1313.2
optimizer_state: dropped
