algo: ppo
env_id: dovs_gym/DynamicObstacles-v0
env_kwargs:
  reward_weights: {progress: 1.0, goal: 10.0, collision: -10.0, time: -0.3}
  scenario: crossing
  n_obstacles: 12
observation:
  type: dovs
  params: {horizon: 5.0, n_v: 20, n_w: 40, margin: 0.03, encoding: time}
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
  env_kwargs:
    reward_weights: {progress: 1.0, goal: 10.0, collision: -10.0, time: -0.3}
  pretrain: {policy: dovs, episodes: 100, epochs: 40, seed: 3000000, dagger_rounds: 16, dagger_episodes: 40, dagger_epochs: 15}
eval: {every: 0, episodes: 50, seed: 1000000}
checkpoint_every: 100000
versions: {python: 3.11.7, dovs-gym: 0.1.0, stable-baselines3: 2.9.2, torch: 2.13.0+cpu, gymnasium: 1.4.0, numpy: 2.4.6, scipy: 1.17.1,
  pymunk: 7.4.0}
command: python -m train --algo ppo --obs dovs --scenario crossing --n-obstacles 12 --shield --hyperparams train/hyperparams/ppo_dagger.yml
  --out /tmp/bc/ship1 --eval-every 0 --no-progress
pretrained:
  action_loss: 0.0043139324495190135
  value_loss: 0.3736179134224855
  teacher_success_rate: 1.0
  dagger:
  - {learner_success_rate: 0.375, learner_time_to_goal: 24.049999999999958, labels: 16101, action_loss: 0.003865095984412702}
  - {learner_success_rate: 0.95, learner_time_to_goal: 24.972368421052593, labels: 21359, action_loss: 0.004245736667495865}
  - {learner_success_rate: 0.975, learner_time_to_goal: 22.482051282051234, labels: 26009, action_loss: 0.004231131648881995}
  - {learner_success_rate: 1.0, learner_time_to_goal: 19.83749999999996, labels: 29989, action_loss: 0.003608519928101914}
  - {learner_success_rate: 0.925, learner_time_to_goal: 28.074324324324277, labels: 35744, action_loss: 0.0031506565002631876}
  - {learner_success_rate: 1.0, learner_time_to_goal: 18.766249999999964, labels: 39511, action_loss: 0.002731255004505855}
  - {learner_success_rate: 1.0, learner_time_to_goal: 18.442499999999967, labels: 43214, action_loss: 0.0025743549069422544}
  - {learner_success_rate: 0.95, learner_time_to_goal: 19.02499999999997, labels: 47343, action_loss: 0.00262394298150776}
  - {learner_success_rate: 1.0, learner_time_to_goal: 18.434999999999967, labels: 51043, action_loss: 0.0023355372553622517}
  - {learner_success_rate: 1.0, learner_time_to_goal: 19.254999999999967, labels: 54907, action_loss: 0.002234931533235448}
  - {learner_success_rate: 1.0, learner_time_to_goal: 17.78374999999997, labels: 58478, action_loss: 0.0023076654196679705}
  - {learner_success_rate: 1.0, learner_time_to_goal: 17.97124999999997, labels: 62087, action_loss: 0.0020527478344195024}
  - {learner_success_rate: 1.0, learner_time_to_goal: 18.466249999999967, labels: 65796, action_loss: 0.0020866959669729843}
  - {learner_success_rate: 1.0, learner_time_to_goal: 17.966249999999967, labels: 69405, action_loss: 0.0018981132572435616}
  - {learner_success_rate: 0.975, learner_time_to_goal: 17.466666666666633, labels: 72891, action_loss: 0.001872067135910475}
  - {learner_success_rate: 1.0, learner_time_to_goal: 17.87749999999997, labels: 76481, action_loss: 0.0017280913825706262}
status: done
trained_timesteps: 0
wall_time_s: 0.1
optimizer_state: dropped
