"""The ``zoo_configs/<algo>.yml`` files written from one source: Table 2's values shared by every algorithm,
Table 3's action repeats from ``sb3_rap.envs.dmc.ACTION_REPEAT``, the registered env ids, and each
algorithm's own lines. ``python -m sb3_rap.experiments.zoo_files`` rewrites the files; tests/test_zoo.py
checks that they are in sync. rl_zoo3 reads the files as they are.
"""

from __future__ import annotations

from sb3_rap.algos.registry import ALGORITHMS
from sb3_rap.envs.backgrounds import BACKGROUNDS
from sb3_rap.envs.carla import CarlaEnv
from sb3_rap.envs.dmc import ACTION_REPEAT
from sb3_rap.envs.registration import ROBOSUITE_TASKS, dmc_id, pendulum_id, robosuite_id
from sb3_rap.validation import keyword_defaults

# What each algorithm's learning rate also trains, and its own keys (comment line first).
TRAINED_TOO = {
    "rapsac": ", dynamics and reward heads",
    "pixelsac": "",
    "micosac": "",
    "dbcsac": ", dynamics model and reward decoder",
    "drqsac": "",
}
OWN = {
    "rapsac": """\
  # RAP (Table 2: alpha_P); preset "paper" is Eq. 15 as printed, "official" the released code; the
  # preset sets alpha_RAP (rap_coef): 0.1 in "default" (one backward with TD), Table 2's 0.5 in the others
  preset: default
  dynamics_coef: 1.0e-4
""",
    "pixelsac": "",
    "micosac": """\
  # MICo (Castro et al. 2021): loss weight and angle weight beta
  mico_weight: 0.5
  beta: 0.1
""",
    "dbcsac": """\
  # DBC (Zhang et al. 2021, released configuration)
  bisim_coef: 0.5
  dynamics_coef: 1.0
  reward_coef: 1.0
""",
    "drqsac": """\
  # DrQ (Yarats et al. 2021): random shift of 4 pixels, K = M = 2 augmentations
  image_pad: 4
  n_augmentations: 2
""",
}

HEADER = """\
# {cls} hyperparameters in rl_zoo3's format, keyed by registered env id:
#   python -m sb3_rap.zoo train --algo {algo} --env DMC-cartpole-swingup-natural-v0
#   sb3-rap run --methods {algo} --tasks DMC-cartpole-swingup-natural-v0 --seeds 0,1,2
# Values: the paper's Table 2 per domain (DMC, Robosuite, CARLA; the 2D highway takes the CARLA
# column with the square-image encoder), action repeats of Table 3 in env_kwargs. n_timesteps counts
# agent steps; environment frames (the paper's x-axis) are agent steps x action repeat.
# Keys starting with "_" are templates for the YAML anchors, not env ids. Read as data only
# (yaml.safe_load); `sb3-rap check-config zoo_configs/{algo}.yml` checks every key and type.

_dmc: &dmc
  n_timesteps: 1000000
  policy: CnnPolicy
  learning_rate: 5.0e-4          # Q-networks, actor, encoder{trained_too}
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
    features_extractor_kwargs: {{features_dim: 100, kernels: [3, 3, 3, 3], channels: 32, strides: [2, 1, 1, 1]}}
{own}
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
    features_extractor_kwargs: {{features_dim: 100, kernels: [5, 3, 3, 3], channels: 64, strides: [2, 2, 2, 2]}}
  env_kwargs: {{action_repeat: {carla_repeat}}}  # App. C.2

_highway: &highway
  <<: *dmc
  n_timesteps: 500000             # App. D.2, Fig. 11
  learning_rate: 1.0e-3
  buffer_size: 100000

# DeepMind Control, Table 3 action repeats; every background (none, natural, noise, color)
"""

TAIL = """\
# Pixel Pendulum (not a paper task, docs/envs.md): the DMC column of Table 2, 100K agent steps
{pendulum}
# Driving
Highway-pixels-v0: *highway
CARLA-Town04-v0: *carla
"""


def _aliased(ids: list[str], anchor: str, body: str) -> str:
    """The first id holds ``body`` under ``anchor``, the others alias it."""
    first, *rest = ids
    return "".join([f"{first}: &{anchor}\n{body}", *(f"{env_id}: *{anchor}\n" for env_id in rest)])


def render(algo: str) -> str:
    """One config file's text.

    :param algo: one of the package's own algorithms (a key of ``OWN``)
    :return: the text of its ``zoo_configs/<algo>.yml``"""
    dmc = "\n".join(
        _aliased(
            [dmc_id(domain, task, b) for b in BACKGROUNDS],
            f"{domain}-{task}",
            f"  <<: *dmc\n  env_kwargs: {{action_repeat: {repeat}}}\n",
        )
        for (domain, task), repeat in ACTION_REPEAT.items()
    )
    robosuite = "".join(
        f"{robosuite_id(task, distracted)}: *robosuite\n"
        for task in ROBOSUITE_TASKS
        for distracted in (False, True)
    )
    pendulum_body = "  <<: *dmc\n  n_timesteps: 100000\n"
    pendulum = _aliased(
        [pendulum_id(b, d) for b in BACKGROUNDS for d in (False, True)], "pixel-pendulum", pendulum_body
    )
    header = HEADER.format(
        cls=ALGORITHMS[algo].cls.__name__,
        algo=algo,
        trained_too=TRAINED_TOO[algo],
        own=OWN[algo],
        carla_repeat=keyword_defaults(CarlaEnv)["action_repeat"],
    )
    robosuite_part = f"\n# Robosuite (one control step per agent step)\n{robosuite}\n"
    return header + dmc + robosuite_part + TAIL.format(pendulum=pendulum)


def write_all() -> None:
    """Rewrite every ``zoo_configs/<algo>.yml`` of the package's own algorithms."""
    for algo in OWN:
        ALGORITHMS[algo].config.write_text(render(algo))


if __name__ == "__main__":
    write_all()
