algo: sac
env_id: dovs_gym/DynamicObstacles-v0
env_kwargs:
  reward_weights: {progress: 1.0, goal: 10.0, collision: -10.0, time: -0.1}
  scenario: crossing
  n_obstacles: 6
observation:
  type: dovs
  params: {horizon: 3.0, n_v: 20, n_w: 40, margin: 0.03}
normalize: false
shield: null
n_envs: 4
vec_env: subproc
seed: 0
timesteps: 300000
hyperparams_file: train/hyperparams/sac.yml
hyperparams_key: crossing-dovs
hyperparams:
  n_envs: 4
  n_timesteps: 500000
  policy: MlpPolicy
  normalize: false
  learning_rate: 0.00073
  buffer_size: 300000
  batch_size: 256
  ent_coef: auto
  gamma: 0.98
  tau: 0.02
  train_freq: 8
  gradient_steps: 8
  learning_starts: 10000
  policy_kwargs:
    net_arch: [256, 256]
  env_kwargs:
    reward_weights: {progress: 1.0, goal: 10.0, collision: -10.0, time: -0.1}
  observation_kwargs: {horizon: 3.0, n_v: 20, n_w: 40, margin: 0.03}
eval: {every: 50000, episodes: 100, seed: 1000000}
checkpoint_every: 50000
versions: {python: 3.11.7, dovs-gym: 0.1.0, stable-baselines3: 2.9.2, torch: 2.13.0+cpu, gymnasium: 1.4.0, numpy: 2.4.6, scipy: 1.17.1,
  pymunk: 7.4.0}
command: python -m train --algo sac --scenario crossing --obs dovs --n-obstacles 6 --timesteps 300000 --out /tmp/sac6/run
  --eval-every 50000 --eval-episodes 100 --checkpoint-every 50000 --no-progress
status: checkpoint
trained_timesteps: 200000
wall_time_s: 6054.9
shipped_checkpoint: 200000
optimizer_state: dropped
