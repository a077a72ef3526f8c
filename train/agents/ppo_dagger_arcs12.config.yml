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
  penalty: 0.0
  settings: {kind: dovs, horizon: 2.8333333333333335, wheel_steps: 9, track_obstacles: true}
n_envs: 2
vec_env: subproc
seed: 0
timesteps: 0
hyperparams_file: train/hyperparams/ppo_dagger.yml
hyperparams_key: arcs-dovs
hyperparams:
  n_envs: 2
  n_timesteps: 0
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
      pi: [256, 256]
      vf: [256, 128]
    activation_fn: tanh
    log_std_init: -1.0
  observation_kwargs: {horizon: 5.0, n_v: 20, n_w: 40, margin: 0.03, encoding: time, track_obstacles: true}
  env_kwargs:
    reward_weights: {progress: 1.0, goal: 10.0, collision: -10.0, time: -0.3}
  pretrain: {policy: dovs, episodes: 100, epochs: 40, seed: 3000000, dagger_rounds: 16, dagger_episodes: 40, dagger_epochs: 15}
eval: {every: 50000, episodes: 50, seed: 1000000}
checkpoint_every: 100000
versions: {python: 3.11.7, dovs-gym: 0.1.0, stable-baselines3: 2.9.2, torch: 2.13.0+cpu, gymnasium: 1.4.0, numpy: 2.4.6, scipy: 1.17.1,
  pymunk: 7.4.0}
command: python -m train --algo ppo --obs dovs --scenario arcs --n-obstacles 12 --timesteps 0 --shield --hyperparams train/hyperparams/ppo_dagger.yml
  --out /tmp/bc/arcs12t --no-progress
pretrained:
  action_loss: 0.0046280829132331865
  value_loss: 2.5981731345646675
  teacher_success_rate: 0.96
  dagger:
  - {learner_success_rate: 0.55, learner_time_to_goal: 20.5931818181818, labels: 11824, action_loss: 0.006196694491832506}
  - {learner_success_rate: 0.725, learner_time_to_goal: 19.00344827586204, labels: 16007, action_loss: 0.006332425779497265}
  - {learner_success_rate: 0.75, learner_time_to_goal: 14.168333333333317, labels: 18946, action_loss: 0.004418751689787098}
  - {learner_success_rate: 0.825, learner_time_to_goal: 15.821212121212097, labels: 21894, action_loss: 0.004150896448977809}
  - {learner_success_rate: 0.75, learner_time_to_goal: 13.181666666666652, labels: 24446, action_loss: 0.004090738907165869}
  - {learner_success_rate: 0.85, learner_time_to_goal: 13.949999999999998, labels: 27144, action_loss: 0.004462503369274801}
  - {learner_success_rate: 0.825, learner_time_to_goal: 14.190909090909072, labels: 29831, action_loss: 0.0034732525768034163}
  - {learner_success_rate: 0.725, learner_time_to_goal: 15.591379310344806, labels: 32877, action_loss: 0.0040469345130793675}
  - {learner_success_rate: 0.725, learner_time_to_goal: 18.922413793103438, labels: 36409, action_loss: 0.0033755886333141057}
  - {learner_success_rate: 0.8, learner_time_to_goal: 13.410937499999985, labels: 38912, action_loss: 0.0033817204744800143}
  - {learner_success_rate: 0.75, learner_time_to_goal: 13.521666666666649, labels: 41496, action_loss: 0.0026969430991147718}
  - {learner_success_rate: 0.85, learner_time_to_goal: 12.663235294117635, labels: 43950, action_loss: 0.0030086726268522433}
  - {learner_success_rate: 0.775, learner_time_to_goal: 14.280645161290309, labels: 46615, action_loss: 0.003333060356802223}
  - {learner_success_rate: 0.775, learner_time_to_goal: 14.422580645161277, labels: 49472, action_loss: 0.002724975158056938}
  - {learner_success_rate: 0.725, learner_time_to_goal: 17.47241379310342, labels: 52958, action_loss: 0.002437341260089212}
  - {learner_success_rate: 0.8, learner_time_to_goal: 13.292187499999985, labels: 55463, action_loss: 0.002417560635598316}
  wall_time_s: 2015.4
status: done
trained_timesteps: 0
wall_time_s: 25.3
optimizer_state: dropped
