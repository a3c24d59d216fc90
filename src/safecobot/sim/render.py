"""Offscreen rendering of the cell for reports: snapshots (PNG) and short animations (GIF).

Rendering needs an OpenGL context without a screen; MuJoCo's EGL backend provides one
(``MUJOCO_GL=egl``, set by :mod:`safecobot.sim` unless the environment chooses otherwise).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..errors import ConfigurationError, InputValueError


def _camera(lookat=(0.0, 0.0, 1.2), distance=3.2, azimuth=135.0, elevation=-25.0):
    import mujoco

    cam = mujoco.MjvCamera()
    cam.lookat[:] = lookat
    cam.distance, cam.azimuth, cam.elevation = distance, azimuth, elevation
    return cam


class CellRenderer:
    """Renders a compiled cell from a free camera looking at the table.

    Parameters
    ----------
    mj : mujoco.MjModel
    width, height : int
        Image size [px] (at most the model's offscreen buffer, 640 x 480 by default).
    lookat, distance, azimuth, elevation :
        Free-camera placement (world frame, m and degrees).

    Raises
    ------
    ConfigurationError
        If the image size does not fit the model's offscreen buffer, or no OpenGL backend is
        available for offscreen rendering (``MUJOCO_GL``).
    """

    def __init__(self, mj, width: int = 640, height: int = 480, **camera) -> None:
        import mujoco

        if width < 16 or height < 16 or width > mj.vis.global_.offwidth or height > mj.vis.global_.offheight:
            raise ConfigurationError(
                f"image size must be 16..{mj.vis.global_.offwidth} x 16..{mj.vis.global_.offheight} px,"
                f" got {width} x {height}"
            )
        try:
            self._renderer = mujoco.Renderer(mj, height, width)
        except Exception as exc:  # no OpenGL context: say how to get one
            raise ConfigurationError(
                f"offscreen rendering is unavailable ({exc}); set MUJOCO_GL=egl (or osmesa) before "
                "mujoco is first imported"
            ) from exc
        self._camera = _camera(**camera)
        self.frames: list[np.ndarray] = []

    def snapshot(self, data) -> np.ndarray:
        """The current scene as an RGB image (height, width, 3) uint8."""
        self._renderer.update_scene(data, camera=self._camera)
        return self._renderer.render().copy()

    def add_frame(self, data) -> None:
        """Append a snapshot to :attr:`frames` (for :meth:`save_gif`)."""
        self.frames.append(self.snapshot(data))

    def save_gif(self, path, fps: float = 10.0) -> Path:
        """Write the collected frames as an animated GIF; returns the path."""
        from PIL import Image

        if not self.frames:
            raise InputValueError("no frames collected: call add_frame() first")
        if not (isinstance(fps, (int, float)) and 0.0 < fps <= 100.0):
            raise InputValueError(f"fps must be a number in (0, 100] frames per second, got {fps!r}")
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        images = [Image.fromarray(f) for f in self.frames]
        images[0].save(path, save_all=True, append_images=images[1:], duration=int(1000 / fps), loop=0)
        return path

    def close(self) -> None:
        self._renderer.close()


def save_png(image: np.ndarray, path) -> Path:
    """Write an RGB image (h, w, 3) uint8 as PNG."""
    from PIL import Image

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    Image.fromarray(image).save(path)
    return path
