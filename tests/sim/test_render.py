"""Offscreen snapshots and GIF animations of the cell."""

import numpy as np
import pytest
from PIL import Image

import safecobot as sc
from safecobot.errors import ConfigurationError, InputValueError
from safecobot.sim import CellRenderer, TwinRobot, save_png


def test_snapshot_and_animation(tmp_path):
    twin = TwinRobot(sc.robots.iiwa14(), q0=sc.robots.HOME)
    r = CellRenderer(twin.mj, 320, 240)
    img = r.snapshot(twin.data)
    assert img.shape == (240, 320, 3) and img.dtype == np.uint8
    assert img.std() > 10  # not a blank frame: the robot and the table are in view
    save_png(img, tmp_path / "cell.png")
    assert Image.open(tmp_path / "cell.png").size == (320, 240)
    target = sc.robots.HOME.copy()
    for k in range(300):
        target[0] += 0.5e-3  # 0.5 rad/s on joint 1
        twin.command_joint_positions(target)
        twin.step()
        if k % 100 == 0:
            r.add_frame(twin.data)
    assert not np.array_equal(r.frames[0], r.frames[-1])  # the robot moved
    gif = Image.open(r.save_gif(tmp_path / "run.gif"))
    assert gif.n_frames == 3
    r.close()


def test_bad_sizes_and_empty_animation():
    twin = TwinRobot(sc.robots.iiwa7())
    with pytest.raises(ConfigurationError, match=r"image size must be 16\.\.640 x 16\.\.480 px, got 4000 x 100"):
        CellRenderer(twin.mj, 4000, 100)
    r = CellRenderer(twin.mj, 64, 48)
    with pytest.raises(InputValueError, match="no frames collected"):
        r.save_gif("/tmp/never.gif")
    r.add_frame(twin.data)
    with pytest.raises(InputValueError, match="fps"):
        r.save_gif("/tmp/never.gif", fps=0.0)
    r.close()
