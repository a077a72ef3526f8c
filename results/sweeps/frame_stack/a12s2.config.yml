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
vec_env: dummy
seed: 0
timesteps: 0
hyperparams_file: /tmp/s28/stack2.yml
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
  frame_stack: 2
  env_kwargs:
    reward_weights: {progress: 1.0, goal: 10.0, collision: -10.0, time: -0.3}
  pretrain: {policy: dovs, episodes: 100, epochs: 40, seed: 3000000, dagger_rounds: 16, dagger_episodes: 40, dagger_epochs: 15}
eval: {every: 0, episodes: 50, seed: 1000000}
checkpoint_every: 100000
versions: {python: 3.11.7, dovs-gym: 0.1.0, stable-baselines3: 2.9.2, torch: 2.13.0+cpu, gymnasium: 1.4.0, numpy: 2.4.6, scipy: 1.17.1,
  pymunk: 7.4.0}
command: python -m train --algo ppo --obs dovs --scenario arcs --n-obstacles 12 --timesteps 0 --shield --hyperparams /tmp/s28/stack2.yml
  --out /tmp/s28/runs/a12s2 --eval-every 0 --no-progress
pretrained:
  action_loss: 0.004944618906510606
  value_loss: 1.3772718626461888
  teacher_success_rate: 0.96
  dagger:
  - {learner_success_rate: 0.725, learner_time_to_goal: 21.6706896551724, labels: 10335, action_loss: 0.006024054925704945}
  - {learner_success_rate: 0.5, learner_time_to_goal: 23.562499999999982, labels: 14819, action_loss: 0.005168631024314532}
  - {learner_success_rate: 0.65, learner_time_to_goal: 16.72307692307691, labels: 18307, action_loss: 0.0044804349232969885}
  - {learner_success_rate: 0.675, learner_time_to_goal: 16.753703703703685, labels: 21506, action_loss: 0.00441811507021511}
  - {learner_success_rate: 0.7, learner_time_to_goal: 17.110714285714266, labels: 24654, action_loss: 0.003660396140204309}
  - {learner_success_rate: 0.85, learner_time_to_goal: 13.070588235294105, labels: 27245, action_loss: 0.0032701007400380076}
  - {learner_success_rate: 0.725, learner_time_to_goal: 15.687931034482743, labels: 30272, action_loss: 0.003664781788891552}
  - {learner_success_rate: 0.7, learner_time_to_goal: 15.8642857142857, labels: 33241, action_loss: 0.0029648505621051647}
  - {learner_success_rate: 0.7, learner_time_to_goal: 16.312499999999982, labels: 36437, action_loss: 0.0031590457244189056}
  - {learner_success_rate: 0.9, learner_time_to_goal: 14.33194444444443, labels: 39296, action_loss: 0.0028379132387562293}
  - {learner_success_rate: 0.75, learner_time_to_goal: 15.921666666666642, labels: 42387, action_loss: 0.002462255033600533}
  - {learner_success_rate: 0.8, learner_time_to_goal: 14.88593749999998, labels: 45190, action_loss: 0.002760386136246086}
  - {learner_success_rate: 0.825, learner_time_to_goal: 14.774242424242404, labels: 48225, action_loss: 0.0023711139469215826}
  - {learner_success_rate: 0.775, learner_time_to_goal: 16.425806451612882, labels: 51402, action_loss: 0.002169496328454172}
  - {learner_success_rate: 0.825, learner_time_to_goal: 14.080303030303014, labels: 54372, action_loss: 0.0025322502455961873}
  - {learner_success_rate: 0.65, learner_time_to_goal: 12.992307692307678, labels: 56769, action_loss: 0.0022886803198656175}
  wall_time_s: 1658.3
status: done
trained_timesteps: 0
wall_time_s: 0.1
