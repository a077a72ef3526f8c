algo: ppo
env_id: dovs_gym/DynamicObstacles-v0
env_kwargs:
  reward_weights: {progress: 1.0, goal: 10.0, collision: -10.0, time: -0.3}
  scenario: arcs
  n_obstacles: 12
observation:
  type: dovs
  params: {horizon: 5.0, n_v: 20, n_w: 40, margin: 0.03, encoding: time, track_obstacles: true}
normalize: false
shield:
  options: {}
  penalty: 0.5
  settings: {kind: dovs, horizon: 2.8333333333333335, wheel_steps: 9, track_obstacles: true}
trained_agent: {path: train/agents/ppo_dagger_arcs12.zip, sha256: 96c5d036e9d9ad13}
n_envs: 8
vec_env: dummy
seed: 0
timesteps: 400000
hyperparams_file: train/hyperparams/ppo_finetune.yml
hyperparams_key: arcs-dovs
hyperparams:
  n_envs: 8
  n_timesteps: 500000
  policy: MlpPolicy
  normalize: false
  n_steps: 256
  batch_size: 256
  n_epochs: 5
  gamma: 0.99
  gae_lambda: 0.95
  learning_rate: 2.0e-05
  clip_range: 0.1
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  policy_kwargs:
    net_arch:
      pi: [256, 256]
      vf: [256, 128]
    activation_fn: tanh
    log_std_init: -2.5
  observation_kwargs: {horizon: 5.0, n_v: 20, n_w: 40, margin: 0.03, encoding: time, track_obstacles: true}
  env_kwargs:
    reward_weights: {progress: 1.0, goal: 10.0, collision: -10.0, time: -0.3}
eval: {every: 50000, episodes: 50, seed: 1000000}
checkpoint_every: 50000
versions: {python: 3.11.7, dovs-gym: 0.1.0, stable-baselines3: 2.9.2, torch: 2.13.0+cpu, gymnasium: 1.4.0, numpy: 2.4.6, scipy: 1.17.1,
  pymunk: 7.4.0}
command: python -m train --algo ppo --obs dovs --scenario arcs --n-obstacles 12 --shield --shield-penalty 0.5 --hyperparams
  train/hyperparams/ppo_finetune.yml -i train/agents/ppo_dagger_arcs12.zip --timesteps 400000 --eval-every 50000 --eval-episodes
  50 --checkpoint-every 50000 --out /tmp/s31/ft_arcs12 --no-progress
status: checkpoint
trained_timesteps: 150000
wall_time_s: 2853.7
shipped_checkpoint: 150000
optimizer_state: dropped
