"""Headless OpenGL for MuJoCo: a default backend, and one clear error when no backend works."""

from __future__ import annotations

import os
import sys


class GLBackendError(RuntimeError):
    """MuJoCo could not render offscreen with the selected OpenGL backend."""


def set_default_gl_backend() -> None:
    """Select EGL on Linux when ``MUJOCO_GL`` is unset; it only takes effect before mujoco is imported."""
    if sys.platform.startswith("linux"):
        os.environ.setdefault("MUJOCO_GL", "egl")


def gl_backend_error(exc: BaseException) -> GLBackendError:
    """Wrap a failure to load or use the OpenGL backend in an error that says how to fix it.

    :param exc: the exception raised by mujoco / dm_control / robosuite
    :return: the error to raise (``raise gl_backend_error(exc) from exc``)
    """
    backend = os.environ.get("MUJOCO_GL", "<unset>")
    return GLBackendError(
        f"MuJoCo could not render offscreen with MUJOCO_GL={backend} ({type(exc).__name__}: {exc}). "
        "Fix: without a display use MUJOCO_GL=egl and install the EGL/Mesa libraries "
        "(Debian/Ubuntu: apt-get install libegl1 libgl1-mesa-dri), or MUJOCO_GL=osmesa with libosmesa6; "
        "MUJOCO_GL=glfw needs a display. Set the variable before Python imports mujoco."
    )
