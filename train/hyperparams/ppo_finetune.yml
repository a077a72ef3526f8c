# PPO fine-tuning of a trained agent (pass --trained-agent), here the DAgger clone of the DOVS planner on arcs-12
# (train/agents/ppo_dagger_arcs12.zip) behind the shield (--shield --shield-penalty 0.5): its networks, observation
# and rewards; a small learning rate and step clipping, and a tenth of the exploration noise that the cloning left
# (log std -2.5 for -1.0), so that the rollouts start from about the clone's own behaviour.
arcs-dovs:
  n_envs: 8
  n_timesteps: 500000
  policy: MlpPolicy
  normalize: false
  n_steps: 256
  batch_size: 256
  n_epochs: 5
  gamma: 0.99
  gae_lambda: 0.95
  learning_rate: 2.0e-5
  clip_range: 0.1
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  policy_kwargs: {net_arch: {pi: [256, 256], vf: [256, 128]}, activation_fn: tanh, log_std_init: -2.5}
  observation_kwargs: {horizon: 5.0, n_v: 20, n_w: 40, margin: 0.03, encoding: time, track_obstacles: true}
  env_kwargs:
    reward_weights: {progress: 1.0, goal: 10.0, collision: -10.0, time: -0.3}
