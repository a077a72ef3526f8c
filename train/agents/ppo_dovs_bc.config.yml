algo: ppo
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
n_envs: 8
vec_env: subproc
seed: 0
timesteps: 300000
hyperparams_file: train/hyperparams/ppo_dovs_bc.yml
hyperparams_key: crossing-dovs
hyperparams:
  n_envs: 8
  n_timesteps: 300000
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
    log_std_init: -1.0
  observation_kwargs: {horizon: 3.0, n_v: 20, n_w: 40, margin: 0.03}
  env_kwargs:
    reward_weights: {progress: 1.0, goal: 10.0, collision: -10.0, time: -0.1}
  pretrain: {policy: dovs, episodes: 200, epochs: 30, seed: 3000000}
eval: {every: 100000, episodes: 50, seed: 1000000}
checkpoint_every: 100000
versions: {python: 3.11.7, dovs-gym: 0.1.0, stable-baselines3: 2.9.2, torch: 2.13.0+cpu, gymnasium: 1.4.0, numpy: 2.4.6, scipy: 1.17.1,
  pymunk: 7.4.0}
command: python -m train --algo ppo --scenario crossing --n-obstacles 6 --obs dovs --timesteps 300000 --out runs/ppo_dovs_bc
  --hyperparams train/hyperparams/ppo_dovs_bc.yml --eval-every 100000 --eval-episodes 50 --no-progress
pretrained: {action_loss: 0.002870676036779572, value_loss: 0.10072405815010599, teacher_success_rate: 1.0}
status: done
trained_timesteps: 200000  # the run's checkpoint at 200,000 steps (of 301,056), best on 100 validation episodes
wall_time_s: 712.3
