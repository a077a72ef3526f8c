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
hyperparams_file: /tmp/s27/stack.yml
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
  frame_stack: 4
  env_kwargs:
    reward_weights: {progress: 1.0, goal: 10.0, collision: -10.0, time: -0.3}
  pretrain: {policy: dovs, episodes: 100, epochs: 40, seed: 3000000, dagger_rounds: 16, dagger_episodes: 40, dagger_epochs: 15}
eval: {every: 0, episodes: 50, seed: 1000000}
checkpoint_every: 100000
versions: {python: 3.11.7, dovs-gym: 0.1.0, stable-baselines3: 2.9.2, torch: 2.13.0+cpu, gymnasium: 1.4.0, numpy: 2.4.6, scipy: 1.17.1,
  pymunk: 7.4.0}
command: python -m train --algo ppo --obs dovs --scenario arcs --n-obstacles 12 --timesteps 0 --shield --hyperparams /tmp/s27/stack.yml
  --out /tmp/s27/runs/a12s4 --eval-every 0 --no-progress
pretrained:
  action_loss: 0.0022380500009180986
  value_loss: 0.9788218499351677
  teacher_success_rate: 0.96
  dagger:
  - {learner_success_rate: 0.65, learner_time_to_goal: 23.796153846153832, labels: 10605, action_loss: 0.004027321821303475}
  - {learner_success_rate: 0.725, learner_time_to_goal: 19.582758620689624, labels: 14887, action_loss: 0.004264177649093052}
  - {learner_success_rate: 0.725, learner_time_to_goal: 18.822413793103443, labels: 18654, action_loss: 0.0037630037172440164}
  - {learner_success_rate: 0.6, learner_time_to_goal: 25.350000000000005, labels: 23406, action_loss: 0.0038251036215841095}
  - {learner_success_rate: 0.7, learner_time_to_goal: 15.33928571428569, labels: 26294, action_loss: 0.00340604073468392}
  - {learner_success_rate: 0.8, learner_time_to_goal: 16.348437499999974, labels: 29345, action_loss: 0.0031401289926235995}
  - {learner_success_rate: 0.7, learner_time_to_goal: 17.4642857142857, labels: 33750, action_loss: 0.0032006989649324504}
  - {learner_success_rate: 0.65, learner_time_to_goal: 15.23076923076921, labels: 36695, action_loss: 0.002876346144589312}
  - {learner_success_rate: 0.675, learner_time_to_goal: 20.17037037037036, labels: 40566, action_loss: 0.0032954078646481788}
  - {learner_success_rate: 0.65, learner_time_to_goal: 15.986538461538439, labels: 43930, action_loss: 0.003169316217988465}
  - {learner_success_rate: 0.7, learner_time_to_goal: 19.41607142857141, labels: 47319, action_loss: 0.002562529144716795}
  - {learner_success_rate: 0.675, learner_time_to_goal: 16.06481481481479, labels: 50933, action_loss: 0.0024469270440005157}
  - {learner_success_rate: 0.775, learner_time_to_goal: 16.579032258064494, labels: 53969, action_loss: 0.002277503449283399}
  - {learner_success_rate: 0.775, learner_time_to_goal: 19.446774193548357, labels: 57766, action_loss: 0.002114195562938209}
  - {learner_success_rate: 0.825, learner_time_to_goal: 17.98787878787876, labels: 61464, action_loss: 0.0024268444516271255}
  - {learner_success_rate: 0.625, learner_time_to_goal: 16.335999999999974, labels: 64478, action_loss: 0.0020715193347500306}
  wall_time_s: 2949.2
status: done
trained_timesteps: 0
wall_time_s: 0.4
