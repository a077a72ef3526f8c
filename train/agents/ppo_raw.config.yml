algo: ppo
env_id: dovs_gym/DynamicObstacles-v0
env_kwargs:
  reward_weights: {progress: 1.0, goal: 10.0, collision: -10.0, time: -0.1}
  scenario: crossing
  n_obstacles: 6
observation:
  type: raw
  params: {}
normalize: {norm_obs: true, norm_reward: false}
n_envs: 8
vec_env: subproc
seed: 0
timesteps: 6000000
hyperparams_file: train/hyperparams/ppo.yml
hyperparams_key: crossing
hyperparams:
  n_envs: 8
  n_timesteps: 3000000
  policy: MultiInputPolicy
  normalize: {norm_obs: true, norm_reward: false}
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
      pi: [128, 128]
      vf: [128, 128]
    activation_fn: tanh
  env_kwargs:
    reward_weights: {progress: 1.0, goal: 10.0, collision: -10.0, time: -0.1}
eval: {every: 100000, episodes: 50, seed: 1000000}
checkpoint_every: 100000
versions: {python: 3.11.7, dovs-gym: 0.1.0, stable-baselines3: 2.9.2, torch: 2.13.0+cpu, gymnasium: 1.4.0, numpy: 2.4.6, scipy: 1.17.1,
  pymunk: 7.4.0}
command: python -m train --algo ppo --obs raw --scenario crossing --n-obstacles 6 --timesteps 6000000 --n-envs 8 --seed 0
  --out runs/ppo-raw-crossing6 --eval-every 100000 --eval-episodes 50 --force
status: checkpoint
trained_timesteps: 1600000
shipped_checkpoint: 1600000
optimizer_state: dropped
wall_time_s: 4113
wall_time_note: to this checkpoint, on 2 cores shared with the other agent's run and with other engineers' tests; the run
  was then stopped (killed) and this checkpoint shipped
