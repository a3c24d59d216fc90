"""Precision hand-guiding on the twin: a simulated operator pushes the handle 100 mm along base +y.

The controller (thesis sec. 4.1) reads only what a real one would (measured joints, the flange F/T
sensor) and streams joint positions; the TCP stays on its line although the push leans off-axis
and trembles. The joint-level baseline under the same push is printed for comparison.

Run: python examples/handguide_line.py
"""

import numpy as np

import safecobot as sc
from safecobot.control.handguide import (
    HandGuidingTool,
    JointAdmittanceHandGuiding,
    PreciseHandGuiding,
    PreciseHandGuidingConfig,
)
from safecobot.sim import PRECISION_SERVO, CellLayout, ToolLoad, TwinRobot
from safecobot.sim.operator import SimulatedOperator, Stroke

T_handle = np.eye(4)
T_handle[2, 3] = 0.12  # the handle, 12 cm beyond the media flange
model = sc.robots.iiwa14("media_flange_electric", tool=T_handle)
load = ToolLoad(1.2, (0.0, 0.0, -0.05), np.diag([4e-3, 4e-3, 2e-3]))  # what the F/T sensor carries
target = sc.kinematics.tcp_pose(model, sc.robots.HOME)
target[:3, 3] = (0.5, -0.05, 0.45)
q0 = sc.kinematics.inverse(model, target, sc.robots.HOME).q


def run(kind: str) -> np.ndarray:
    op = SimulatedOperator((Stroke((0.0, 1.0, 0.0), length=0.1, force=20.0),), seed=0)
    twin = TwinRobot(model, CellLayout(**PRECISION_SERVO), tool=load, q0=q0)  # an industrial position servo
    twin.command_joint_positions(q0)
    twin.step(300)  # settle before reading sensors
    twin.hooks = (op.apply,)
    if kind == "precise":
        ctrl = PreciseHandGuiding(
            model, HandGuidingTool.at_flange(model, load.mass, load.com), PreciseHandGuidingConfig(dt=twin.period)
        )
    else:
        ctrl = JointAdmittanceHandGuiding(model)
    ctrl.reset(q0)
    path = []
    while not op.done and len(path) < 4000:
        q = twin.joint_positions()
        if kind == "precise":
            cmd, _info = ctrl.step(q, twin.flange_wrench())
        else:
            cmd, _info = ctrl.step(q, twin.external_torques())
        twin.command_joint_positions(cmd)
        twin.step()
        path.append(sc.kinematics.tcp_pose(model, twin.joint_positions())[:3, 3])
    return np.array(path)


for kind in ("precise", "joint-level"):
    path = run(kind)
    rel = path - path[0]
    off = np.linalg.norm(rel[:, [0, 2]], axis=1).max()
    print(f"{kind:12s}: travel {rel[:, 1].max() * 1e3:6.1f} mm along y, largest off-axis deviation {off * 1e3:7.3f} mm")
