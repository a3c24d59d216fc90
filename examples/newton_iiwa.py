"""The Newton-method avoidance (thesis sec. 3.4) driving the iiwa on the twin past a post.

A post stands beside the straight line from A to B; the damped Newton step on the potential field
(attraction of the TCP to B, repulsion of every robot capsule from the post and from the table
top, joint limits) bends the arm around it. The same controller runs on the real robot through
``safecobot.interfaces.kst.KstClient``, which implements the same Robot protocol as the twin.

Run: ``python examples/newton_iiwa.py`` (about 10 s).
"""

from __future__ import annotations

import numpy as np

from safecobot import geometry, kinematics, robots
from safecobot.control.newton import NewtonAvoidanceController
from safecobot.sim import CellLayout, TwinRobot, capsule_fixtures_part

A, B = np.array([0.55, -0.40, 0.35]), np.array([0.55, 0.40, 0.35])  # base frame [m]
POST = np.array([[0.68, 0.0, 0.0, 0.68, 0.0, 0.45, 0.04]])  # start, end, radius [m]


def main(seconds: float = 8.0) -> None:
    model = robots.iiwa14("media_flange_electric")
    layout = CellLayout()
    T = kinematics.tcp_pose(model, robots.HOME)
    T[:3, 3] = A
    q0 = kinematics.inverse(model, T, robots.HOME).q
    twin = TwinRobot(model, layout, parts=(capsule_fixtures_part(POST, layout.robot_base()),), q0=q0)
    ctrl = NewtonAvoidanceController(model, dt=twin.period, static_obstacles=POST)
    closest = np.inf
    for k in range(int(seconds / twin.period)):
        qd, info = ctrl.step(twin.joint_positions(), twin.joint_velocities(), B)  # no coworker in this cell
        twin.command_joint_velocities(qd)  # joint, speed and TCP-speed limits applied
        twin.step()
        tab = kinematics.capsule_table(model, twin.joint_positions())
        closest = min(
            closest,
            geometry.pairwise(tab[:, :3], tab[:, 3:6], tab[:, 6], POST[:, :3], POST[:, 3:6], POST[:, 6]).distance,
        )
        if k % 1000 == 0:
            print(
                f"t = {twin.time():4.1f} s  TCP {np.round(info.eef, 3)}  error {info.tcp_error * 100:5.1f} cm  "
                f"closest fixture {info.d_min * 100:5.1f} cm"
            )
    tcp = kinematics.tcp_pose(model, twin.joint_positions())[:3, 3]
    print(
        f"final TCP error {np.linalg.norm(tcp - B) * 1000:.1f} mm; closest approach to the post "
        f"{closest * 100:.1f} cm (true distance, robot capsules to the post)"
    )


if __name__ == "__main__":
    main()
