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
vec_env: dummy
seed: 0
timesteps: 0
hyperparams_file: /tmp/s28/stack2.yml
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
  frame_stack: 2
  env_kwargs:
    reward_weights: {progress: 1.0, goal: 10.0, collision: -10.0, time: -0.3}
  pretrain: {policy: dovs, episodes: 100, epochs: 40, seed: 3000000, dagger_rounds: 16, dagger_episodes: 40, dagger_epochs: 15}
eval: {every: 0, episodes: 50, seed: 1000000}
checkpoint_every: 100000
versions: {python: 3.11.7, dovs-gym: 0.1.0, stable-baselines3: 2.9.2, torch: 2.13.0+cpu, gymnasium: 1.4.0, numpy: 2.4.6, scipy: 1.17.1,
  pymunk: 7.4.0}
command: python -m train --algo ppo --obs dovs --scenario crossing --n-obstacles 12 --timesteps 0 --shield --hyperparams /tmp/s28/stack2.yml
  --out /tmp/s28/runs/c12s2 --eval-every 0 --no-progress
pretrained:
  action_loss: 0.0034142285626010114
  value_loss: 0.33847237337180247
  teacher_success_rate: 1.0
  dagger:
  - {learner_success_rate: 0.7, learner_time_to_goal: 25.730357142857105, labels: 14563, action_loss: 0.003438627030679341}
  - {learner_success_rate: 0.325, learner_time_to_goal: 23.41153846153841, labels: 22841, action_loss: 0.0032209812953787166}
  - {learner_success_rate: 1.0, learner_time_to_goal: 24.852499999999953, labels: 27826, action_loss: 0.002945084238959673}
  - {learner_success_rate: 0.95, learner_time_to_goal: 22.059210526315752, labels: 32532, action_loss: 0.0027065522796164356}
  - {learner_success_rate: 0.975, learner_time_to_goal: 24.62820512820509, labels: 37600, action_loss: 0.002704857328542548}
  - {learner_success_rate: 1.0, learner_time_to_goal: 19.599999999999962, labels: 41536, action_loss: 0.0025192704833029607}
  - {learner_success_rate: 0.975, learner_time_to_goal: 20.62820512820509, labels: 45821, action_loss: 0.002364397845145529}
  - {learner_success_rate: 1.0, learner_time_to_goal: 22.11249999999996, labels: 50262, action_loss: 0.002142632106405287}
  - {learner_success_rate: 1.0, learner_time_to_goal: 20.58874999999997, labels: 54394, action_loss: 0.002100720582228987}
  - {learner_success_rate: 0.975, learner_time_to_goal: 20.489743589743565, labels: 58655, action_loss: 0.002262721737329031}
  - {learner_success_rate: 1.0, learner_time_to_goal: 19.167499999999965, labels: 62504, action_loss: 0.0019556962181806864}
  - {learner_success_rate: 1.0, learner_time_to_goal: 18.932499999999965, labels: 66307, action_loss: 0.0017971037442563323}
  - {learner_success_rate: 1.0, learner_time_to_goal: 18.673749999999966, labels: 70057, action_loss: 0.0018190157321594706}
  - {learner_success_rate: 1.0, learner_time_to_goal: 18.862499999999965, labels: 73843, action_loss: 0.001700664503320356}
  - {learner_success_rate: 0.975, learner_time_to_goal: 19.326923076923045, labels: 77688, action_loss: 0.0017715328798849131}
  - {learner_success_rate: 1.0, learner_time_to_goal: 19.179999999999968, labels: 81543, action_loss: 0.001763513112577212}
  wall_time_s: 2011.3
status: done
trained_timesteps: 0
wall_time_s: 0.0
