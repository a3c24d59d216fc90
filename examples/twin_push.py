"""The twin as a robot: hold a pose, get pushed at the tool, read the external torques and the F/T sensor.

Run: python examples/twin_push.py   (writes out/examples/twin_push.png when offscreen rendering works)
"""

import numpy as np

import safecobot as sc
from safecobot.errors import ConfigurationError
from safecobot.sim import CellRenderer, ToolLoad, TwinRobot, save_png

model = sc.robots.iiwa14("media_flange_electric")
twin = TwinRobot(model, tool=ToolLoad(1.0, (0.0, 0.0, 0.05), np.eye(3) * 1e-3), q0=sc.robots.HOME)
twin.command_joint_positions(sc.robots.HOME)  # the target persists: the servos hold the pose
for _ in range(500):
    twin.step()
print("at rest: external torques [N m]", np.round(twin.external_torques(), 3))
print("flange wrench [N, N m] (the tool's weight)", np.round(twin.flange_wrench(), 2))

tool = twin.mj.body("tool").id
twin.data.xfrc_applied[tool, :3] = [0.0, 30.0, 0.0]  # a 30 N sideways push at the tool, world frame
for _ in range(1000):
    twin.step()
print("pushed: external torques [N m]", np.round(twin.external_torques(), 2))
print("joint deflection under the push [mrad]", np.round(1e3 * (twin.joint_positions() - sc.robots.HOME), 2))

try:
    r = CellRenderer(twin.mj, 480, 360)
    print("snapshot:", save_png(r.snapshot(twin.data), "out/examples/twin_push.png"))
    r.close()
except ConfigurationError as err:  # no OpenGL backend for offscreen rendering
    print("no snapshot:", err)
