"""Per-episode visual randomisation of a robosuite scene (paper Sec. 6): arm and table colours,
lighting (position, direction, luminance) and the camera pose.

It edits the compiled MuJoCo model in place (robosuite's colour modder needs mujoco 3.1.1); the
caller re-draws at each episode start, so the scene stays fixed within an episode.
"""

from __future__ import annotations

import re

import mujoco
import numpy as np

# Model fields this randomiser writes; their defaults are restored before each draw.
FIELDS = (
    "geom_rgba",
    "mat_rgba",
    "light_pos",
    "light_dir",
    "light_diffuse",
    "light_ambient",
    "light_specular",
    "cam_pos",
    "cam_quat",
)
_ROBOT_GEOM = re.compile(r"^(?:robot|gripper|fixed_mount|mount)(\d+)_")
LIGHT_SHIFT_M = 0.5  # light position perturbation per axis
LIGHT_TILT = 0.35  # direction perturbation per axis (unit vector, ~20 degrees)
CAMERA_SHIFT_M = 0.05  # camera position perturbation per axis
CAMERA_TILT_RAD = np.deg2rad(5.0)  # camera rotation perturbation, about a random axis


def _part_geoms(model: mujoco.MjModel) -> list[np.ndarray]:
    """Geom ids of each recoloured part: one per robot arm (with its gripper and mount), then the
    table (the floor in scenes without a table, e.g. TwoArmPegInHole)."""
    robots: dict[int, list[int]] = {}
    table = []
    for g in range(model.ngeom):
        name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_GEOM, g) or ""
        match = _ROBOT_GEOM.match(name)
        if match:
            robots.setdefault(int(match.group(1)), []).append(g)
        elif "table" in name:
            table.append(g)
    if not table:
        table = [
            g for g in range(model.ngeom) if mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_GEOM, g) == "floor"
        ]
    return [np.array(ids) for _, ids in sorted(robots.items())] + [np.array(table)]


class SceneRandomizer:
    """Re-draws the look of a robosuite scene.

    :param model: the env's raw ``mujoco.MjModel`` (``env.sim.model._model``)
    :param camera: name of the camera that makes the observations
    """

    def __init__(self, model: mujoco.MjModel, camera: str):
        self.model = model
        self.camera_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, camera)
        self.parts = _part_geoms(model)
        self.defaults = {field: getattr(model, field).copy() for field in FIELDS}

    def randomize(self, rng: np.random.Generator) -> None:
        """Draw new colours, lights and camera pose around the defaults (call ``sim.forward()`` after).

        :param rng: the distraction stream
        """
        m, d = self.model, self.defaults
        for field in FIELDS:
            getattr(m, field)[:] = d[field]
        for geoms in self.parts:
            color = rng.uniform(0.0, 1.0, 3)
            for g in geoms:
                # A geom with a material is drawn in the material's colour. Keeping each piece's
                # brightness keeps dark joints dark and the arm's structure visible.
                mat = m.geom_matid[g]
                rgba = m.mat_rgba[mat] if mat >= 0 else m.geom_rgba[g]
                default = d["mat_rgba"][mat] if mat >= 0 else d["geom_rgba"][g]
                rgba[:3] = color * (0.4 + 0.6 * default[:3].mean())
        for light in range(m.nlight):
            m.light_pos[light] += rng.uniform(-LIGHT_SHIFT_M, LIGHT_SHIFT_M, 3)
            direction = m.light_dir[light] + rng.uniform(-LIGHT_TILT, LIGHT_TILT, 3)
            m.light_dir[light] = direction / np.linalg.norm(direction)
            m.light_diffuse[light] = rng.uniform(0.3, 1.0)
            m.light_ambient[light] = rng.uniform(0.0, 0.3)
            m.light_specular[light] = rng.uniform(0.0, 0.5)
        m.cam_pos[self.camera_id] += rng.uniform(-CAMERA_SHIFT_M, CAMERA_SHIFT_M, 3)
        axis = rng.normal(size=3)
        tilt = np.empty(4)
        mujoco.mju_axisAngle2Quat(tilt, axis / np.linalg.norm(axis), rng.uniform(0.0, CAMERA_TILT_RAD))
        mujoco.mju_mulQuat(m.cam_quat[self.camera_id], tilt, d["cam_quat"][self.camera_id])

    def state(self) -> dict[str, np.ndarray]:
        """:return: copies of the randomised model fields (to compare draws)"""
        return {field: getattr(self.model, field).copy() for field in FIELDS}
