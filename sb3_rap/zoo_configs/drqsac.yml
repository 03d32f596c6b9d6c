# DrQSAC hyperparameters in rl_zoo3's format, keyed by registered env id:
#   python -m sb3_rap.zoo train --algo drqsac --env DMC-cartpole-swingup-natural-v0
#   sb3-rap run --methods drqsac --tasks DMC-cartpole-swingup-natural-v0 --seeds 0,1,2
# Values: the paper's Table 2 per domain (DMC, Robosuite, CARLA; the 2D highway takes the CARLA
# column with the square-image encoder), action repeats of Table 3 in env_kwargs. n_timesteps counts
# agent steps; environment frames (the paper's x-axis) are agent steps x action repeat.
# Keys starting with "_" are templates for the YAML anchors, not env ids. Read as data only
# (yaml.safe_load); `sb3-rap check-config zoo_configs/drqsac.yml` checks every key and type.

_dmc: &dmc
  n_timesteps: 1000000
  policy: CnnPolicy
  learning_rate: 5.0e-4          # Q-networks, actor, encoder
  ent_coef_learning_rate: 1.0e-4  # log alpha
  buffer_size: 1000000
  batch_size: 128
  gamma: 0.99
  tau: 0.01                      # tau_Q
  encoder_tau: 0.05              # tau_phi
  actor_update_interval: 2
  target_update_interval: 2
  policy_kwargs:
    net_arch: [1024, 1024]       # 3 fully connected layers of 1024 (App. B.3)
    features_extractor_kwargs: {features_dim: 100, kernels: [3, 3, 3, 3], channels: 32, strides: [2, 1, 1, 1]}
  # DrQ (Yarats et al. 2021): random shift of 4 pixels, K = M = 2 augmentations
  image_pad: 4
  n_augmentations: 2

_robosuite: &robosuite
  <<: *dmc
  n_timesteps: 500000
  learning_rate: 1.0e-3
  buffer_size: 100000
  actor_update_interval: 1
  target_update_interval: 1

_carla: &carla
  <<: *dmc
  n_timesteps: 100000
  learning_rate: 1.0e-3
  buffer_size: 100000
  policy_kwargs:
    net_arch: [1024, 1024]
    # the 420x84 five-camera view (Table 2, CARLA column)
    features_extractor_kwargs: {features_dim: 100, kernels: [5, 3, 3, 3], channels: 64, strides: [2, 2, 2, 2]}
  env_kwargs: {action_repeat: 8}  # App. C.2

_highway: &highway
  <<: *dmc
  n_timesteps: 500000             # App. D.2, Fig. 11
  learning_rate: 1.0e-3
  buffer_size: 100000

# DeepMind Control, Table 3 action repeats; every background (none, natural, noise, color)
DMC-cartpole-swingup-none-v0: &cartpole-swingup
  <<: *dmc
  env_kwargs: {action_repeat: 8}
DMC-cartpole-swingup-natural-v0: *cartpole-swingup
DMC-cartpole-swingup-noise-v0: *cartpole-swingup
DMC-cartpole-swingup-color-v0: *cartpole-swingup

DMC-cheetah-run-none-v0: &cheetah-run
  <<: *dmc
  env_kwargs: {action_repeat: 4}
DMC-cheetah-run-natural-v0: *cheetah-run
DMC-cheetah-run-noise-v0: *cheetah-run
DMC-cheetah-run-color-v0: *cheetah-run

DMC-finger-spin-none-v0: &finger-spin
  <<: *dmc
  env_kwargs: {action_repeat: 2}
DMC-finger-spin-natural-v0: *finger-spin
DMC-finger-spin-noise-v0: *finger-spin
DMC-finger-spin-color-v0: *finger-spin

DMC-walker-walk-none-v0: &walker-walk
  <<: *dmc
  env_kwargs: {action_repeat: 2}
DMC-walker-walk-natural-v0: *walker-walk
DMC-walker-walk-noise-v0: *walker-walk
DMC-walker-walk-color-v0: *walker-walk

# Robosuite (one control step per agent step)
Robosuite-Door-v0: *robosuite
Robosuite-Door-distracted-v0: *robosuite
Robosuite-TwoArmPegInHole-v0: *robosuite
Robosuite-TwoArmPegInHole-distracted-v0: *robosuite

# Pixel Pendulum (not a paper task, docs/envs.md): the DMC column of Table 2, 100K agent steps
PixelPendulum-none-v0: &pixel-pendulum
  <<: *dmc
  n_timesteps: 100000
PixelPendulum-none-distractor-v0: *pixel-pendulum
PixelPendulum-natural-v0: *pixel-pendulum
PixelPendulum-natural-distractor-v0: *pixel-pendulum
PixelPendulum-noise-v0: *pixel-pendulum
PixelPendulum-noise-distractor-v0: *pixel-pendulum
PixelPendulum-color-v0: *pixel-pendulum
PixelPendulum-color-distractor-v0: *pixel-pendulum

# Driving
Highway-pixels-v0: *highway
CARLA-Town04-v0: *carla
