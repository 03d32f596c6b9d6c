"""Gymnasium envs with visual distractions, registered on import (``--gym-packages sb3_rap.envs``).

Ids: ``DMC-<domain>-<task>-<none|natural|noise|color>-v0`` (and ``DMC-v0`` for any suite task),
``Robosuite-<Door|TwoArmPegInHole>[-distracted]-v0``, ``PixelPendulum-<background>-v0``, ``Highway-pixels-v0``,
``CARLA-Town04-v0``.
See docs/envs.md.
"""

from sb3_rap.envs.registration import env_ids, register_envs
from sb3_rap.envs.rendering import set_default_gl_backend

set_default_gl_backend()  # MUJOCO_GL=egl on Linux unless set; none of the imports above loads mujoco
register_envs()

__all__ = ["env_ids", "register_envs"]
