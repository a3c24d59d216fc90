"""Choosing MuJoCo's OpenGL backend for offscreen rendering before ``mujoco`` is first imported."""

from __future__ import annotations

import ctypes.util
import os
import sys


def prefer_headless_gl() -> None:
    """Use EGL (no screen needed) on Linux without a display, when libEGL is installed.

    Leaves an explicit ``MUJOCO_GL`` alone, and every other platform to MuJoCo's default; without
    a usable backend the twin still runs, only snapshots are unavailable.
    """
    if "MUJOCO_GL" in os.environ or not sys.platform.startswith("linux"):
        return
    if os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"):
        return
    if ctypes.util.find_library("EGL"):
        os.environ["MUJOCO_GL"] = "egl"
