"""Inverse kinematics and null-space self-motion on an iiwa 7 with a tool.

Run: python examples/inverse_kinematics.py
"""

import numpy as np

import safecobot as sc
from safecobot.errors import UnreachablePoseError

tool = np.eye(4)
tool[2, 3] = 0.10  # a 10 cm tool along the flange z axis
m = sc.robots.iiwa7("media_flange_electric", tool=tool)

# A target 10 cm in front of the home TCP, pointing straight down.
T_home = sc.kinematics.tcp_pose(m, sc.robots.HOME)
target = T_home.copy()
target[0, 3] += 0.1
res = sc.kinematics.inverse(m, target, sc.robots.HOME)
print(
    f"IK: success={res.success} in {res.iterations} iterations, "
    f"error {res.position_error:.1e} m / {res.orientation_error:.1e} rad"
)
print("q [deg]:", np.round(np.rad2deg(res.q), 2))

# Null-space self-motion: move the elbow while the TCP stays put (thesis eq. 2.11).
q = res.q.copy()
for _ in range(100):
    J = sc.kinematics.jacobian(m, q)
    q += sc.kinematics.null_space_projector(J) @ np.array([0.01, 0, 0, 0, 0, 0, 0])
drift = np.linalg.norm(sc.kinematics.tcp_pose(m, q)[:3, 3] - target[:3, 3])
print(f"self-motion moved joint 1 by {np.rad2deg(q[0] - res.q[0]):.2f} deg, TCP drift {drift:.1e} m")

# An unreachable pose fails loudly.
far = np.eye(4)
far[:3, 3] = [1.5, 0.0, 0.4]
try:
    sc.kinematics.inverse(m, far, sc.robots.HOME, restarts=2)
except UnreachablePoseError as err:
    print("unreachable:", err)
