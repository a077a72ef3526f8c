algo: ppo
env_id: dovs_gym/DynamicObstacles-v0
env_kwargs:
  reward_weights: {progress: 1.0, goal: 10.0, collision: -10.0, time: -0.3}
  scenario: crossing
  n_obstacles: 12
observation:
  type: dovs
  params: {horizon: 5.0, n_v: 20, n_w: 40, margin: 0.03, encoding: time, track_obstacles: false}
normalize: false
shield:
  options: {}
  penalty: 0.0
  settings: {kind: dovs, horizon: 2.8333333333333335, wheel_steps: 9, track_obstacles: true}
n_envs: 2
vec_env: subproc
seed: 0
timesteps: 0
hyperparams_file: /tmp/s27/stack.yml
hyperparams_key: crossing-dovs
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
  observation_kwargs: {horizon: 5.0, n_v: 20, n_w: 40, margin: 0.03, encoding: time}
  frame_stack: 4
  env_kwargs:
    reward_weights: {progress: 1.0, goal: 10.0, collision: -10.0, time: -0.3}
  pretrain: {policy: dovs, episodes: 100, epochs: 40, seed: 3000000, dagger_rounds: 16, dagger_episodes: 40, dagger_epochs: 15}
eval: {every: 0, episodes: 50, seed: 1000000}
checkpoint_every: 100000
versions: {python: 3.11.7, dovs-gym: 0.1.0, stable-baselines3: 2.9.2, torch: 2.13.0+cpu, gymnasium: 1.4.0, numpy: 2.4.6, scipy: 1.17.1,
  pymunk: 7.4.0}
command: python -m train --algo ppo --obs dovs --scenario crossing --n-obstacles 12 --timesteps 0 --shield --hyperparams /tmp/s27/stack.yml
  --out /tmp/s27/runs/c12s4 --eval-every 0 --no-progress
pretrained:
  action_loss: 0.002820305374610663
  value_loss: 0.30653844803784
  teacher_success_rate: 1.0
  dagger:
  - {learner_success_rate: 0.725, learner_time_to_goal: 23.35689655172409, labels: 14289, action_loss: 0.003128308354013919}
  - {learner_success_rate: 0.975, learner_time_to_goal: 23.779487179487134, labels: 18982, action_loss: 0.0033782870340589937}
  - {learner_success_rate: 0.95, learner_time_to_goal: 25.951315789473647, labels: 24427, action_loss: 0.0030317440072430866}
  - {learner_success_rate: 0.9, learner_time_to_goal: 23.363888888888848, labels: 29494, action_loss: 0.0035248183964437727}
  - {learner_success_rate: 1.0, learner_time_to_goal: 25.377499999999962, labels: 34586, action_loss: 0.0027759087011179832}
  - {learner_success_rate: 1.0, learner_time_to_goal: 23.314999999999962, labels: 39267, action_loss: 0.002918563906761681}
  - {learner_success_rate: 1.0, learner_time_to_goal: 20.468749999999964, labels: 43376, action_loss: 0.002751804961458909}
  - {learner_success_rate: 1.0, learner_time_to_goal: 22.49499999999996, labels: 47889, action_loss: 0.002581394551781487}
  - {learner_success_rate: 0.975, learner_time_to_goal: 21.42692307692303, labels: 52330, action_loss: 0.0026197582095092244}
  - {learner_success_rate: 0.975, learner_time_to_goal: 22.288461538461505, labels: 56938, action_loss: 0.002461751360815093}
  - {learner_success_rate: 1.0, learner_time_to_goal: 19.107499999999966, labels: 60775, action_loss: 0.002427321976630752}
  - {learner_success_rate: 1.0, learner_time_to_goal: 22.077499999999958, labels: 65207, action_loss: 0.0023671030082600365}
  - {learner_success_rate: 0.975, learner_time_to_goal: 19.49743589743586, labels: 69271, action_loss: 0.0022365967136712566}
  - {learner_success_rate: 1.0, learner_time_to_goal: 20.301249999999964, labels: 73349, action_loss: 0.0021760403876911515}
  - {learner_success_rate: 1.0, learner_time_to_goal: 22.853749999999955, labels: 77933, action_loss: 0.002260491786619754}
  - {learner_success_rate: 0.925, learner_time_to_goal: 20.459459459459424, labels: 82141, action_loss: 0.002083643303473838}
  wall_time_s: 3152.7
status: done
trained_timesteps: 0
wall_time_s: 0.2
